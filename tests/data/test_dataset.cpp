#include "tools/data/dataset.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "data/support_tmpdir.hpp"
#include "tools/data/csv.hpp"

namespace tandem::data {
namespace {

constexpr double kDt = 0.005;

// Table at rest for 1 s, then a smooth move in x and y; z still.
Vec3 truth(double t) {
  const double u = std::clamp((t - 1.0) / 4.0, 0.0, 1.0);
  const double s = u * u * u * (10 - 15 * u + 6 * u * u);
  return {0.5 + 1.2 * s, -0.3 + 0.6 * s, 0.75};
}

TrialCsv clean_trial(double duration_s) {
  TrialCsv t;
  for (int k = 0; k * kDt <= duration_s; ++k) {
    t.t_s.push_back(std::round(k * kDt * 1e4) / 1e4);
    t.position_m.push_back(truth(k * kDt));
  }
  return t;
}

void write_set(const std::string& dir, const std::vector<std::pair<ManifestRow, TrialCsv>>& trials) {
  std::vector<ManifestRow> rows;
  for (const auto& [row, csv] : trials) {
    write_trial_csv(dir + "/" + row.file, csv);
    rows.push_back(row);
  }
  write_manifest(dir + "/manifest.csv", rows);
}

TEST(Preprocess, CleanTrialGoesThroughTheCausalFilterUnchanged) {
  const std::string d = testing::fresh_dir("clean");
  const TrialCsv raw = clean_trial(7.0);
  write_set(d, {{{"a.csv", 1, "forward", 1, "sighted", false}, raw}});
  const Dataset ds = load_dataset(d);
  ASSERT_EQ(ds.trials.size(), 1u);
  const TrialSamples& t = ds.trials[0];
  const est::CausalFilter3 f;
  const auto warm = static_cast<std::size_t>(f.warmup_samples());
  ASSERT_EQ(t.samples.size(), raw.t_s.size() - warm);
  // The same filter run on the positions as written gives the same samples.
  std::vector<Vec3> pos;
  for (const auto& p : read_trial_csv(d + "/a.csv").position_m) pos.push_back(p);
  const auto direct = filter_positions(pos, {});
  for (std::size_t k = 0; k < t.samples.size(); k += 37) EXPECT_EQ(t.samples[k], direct[k + warm]);
  EXPECT_EQ(ds.repaired_frames, 0u);
  // And it is the table's velocity, delayed by the filter.
  const std::size_t k = 600 - warm;  // t = 3 s, mid-move
  const double t_s = 3.0 - f.velocity_delay_s(), h = 1e-5;
  EXPECT_NEAR(t.samples[k][0], (truth(t_s + h)[0] - truth(t_s - h)[0]) / (2 * h), 2e-3);
}

TEST(Preprocess, RepeatedFramesAndShortGapsAreBridgedSmoothly) {
  const std::string d = testing::fresh_dir("repair");
  TrialCsv clean = clean_trial(7.0), broken;
  for (std::size_t k = 0; k < clean.t_s.size(); ++k) {
    const bool gap = k >= 500 && k < 512;                // 60 ms occlusion mid-move
    const bool repeat = k == 300 || k == 301 || k == 700;  // frozen frames
    if (gap) continue;
    broken.t_s.push_back(clean.t_s[k]);
    broken.position_m.push_back(repeat ? broken.position_m.back() : clean.position_m[k]);
  }
  write_set(d, {{{"a.csv", 1, "forward", 1, "sighted", false}, clean},
                {{"b.csv", 1, "forward", 2, "sighted", false}, broken}});
  const Dataset ds = load_dataset(d);
  ASSERT_EQ(ds.trials.size(), 2u);
  EXPECT_EQ(ds.repaired_frames, 12u + 3u);
  const auto& a = ds.trials[0];
  const auto& b = ds.trials[1];
  ASSERT_EQ(a.samples.size(), b.samples.size());
  double worst_p = 0, worst_v = 0;
  for (std::size_t k = 0; k < a.samples.size(); ++k) {
    for (std::size_t c = 0; c < 3; ++c) {
      worst_p = std::max(worst_p, std::abs(a.positions_m[k][c] - b.positions_m[k][c]));
      worst_v = std::max(worst_v, static_cast<double>(std::abs(a.samples[k][c] - b.samples[k][c])));
    }
  }
  // Cubic bridge of a move at 0.45 m/s: the slopes span the gap (robust to capture noise), which
  // costs ~0.1 mm over a 60 ms gap, below the capture noise itself.
  EXPECT_LT(worst_p, 2e-4);
  EXPECT_LT(worst_v, 5e-3);  // vs ~0.45 m/s peak speed
}

TEST(Preprocess, LongGapSplitsBadAndShortTrialsAreDropped) {
  const std::string d = testing::fresh_dir("split");
  TrialCsv gap;
  const TrialCsv clean = clean_trial(8.0);
  for (std::size_t k = 0; k < clean.t_s.size(); ++k) {
    if (k >= 700 && k < 760) continue;  // 0.3 s: too long to bridge
    gap.t_s.push_back(clean.t_s[k]);
    gap.position_m.push_back(clean.position_m[k]);
  }
  write_set(d, {{{"gap.csv", 1, "forward", 1, "sighted", false}, gap},
                {{"bad.csv", 1, "forward", 2, "sighted", true}, clean},
                {{"short.csv", 2, "forward", 1, "sighted", false}, clean_trial(1.0)}});
  const Dataset ds = load_dataset(d);
  ASSERT_EQ(ds.trials.size(), 2u);
  EXPECT_EQ(ds.trials[0].segment, 0);
  EXPECT_EQ(ds.trials[1].segment, 1);
  EXPECT_EQ(ds.dropped_bad, 1);
  EXPECT_EQ(ds.dropped_short, 1);
  const auto warm = static_cast<std::size_t>(est::CausalFilter3().warmup_samples());
  EXPECT_EQ(ds.trials[0].samples.size(), 700 - warm);
}

// The noisy sets (eval) and the noise augmentation (train) re-filter a trial's positions; they
// must start from the same filter state as the trial's own samples, also for a segment that
// starts mid-move after a gap, or every noisy window near a start carries a transient the robot
// never sees.
TEST(Preprocess, NoisySamplesRefilterFromTheSameStart) {
  const std::string d = testing::fresh_dir("noisy");
  TrialCsv gap;
  const TrialCsv clean = clean_trial(8.0);
  for (std::size_t k = 0; k < clean.t_s.size(); ++k) {
    if (k >= 500 && k < 560) continue;  // gap at t = 2.5-2.8 s, mid-move
    gap.t_s.push_back(clean.t_s[k]);
    gap.position_m.push_back(clean.position_m[k]);
  }
  write_set(d, {{{"gap.csv", 1, "forward", 1, "sighted", false}, gap}});
  const Dataset ds = load_dataset(d);
  ASSERT_EQ(ds.trials.size(), 2u);
  for (const TrialSamples& t : ds.trials) {
    EXPECT_EQ(noisy_samples(t, 0.0, 5), t.samples) << "segment " << t.segment;
    const auto a = noisy_samples(t, 1e-3, 5), b = noisy_samples(t, 1e-3, 5), c = noisy_samples(t, 1e-3, 6);
    ASSERT_EQ(a.size(), t.samples.size());
    EXPECT_EQ(a, b);
    EXPECT_NE(a, c);
    EXPECT_NE(a, t.samples);
  }
  // Filtering the segment's positions alone would start the filter at rest on a moving table.
  const TrialSamples& moving = ds.trials[1];
  const auto from_rest = filter_positions(moving.positions_m, {});
  EXPECT_GT(std::fabs(from_rest[0][0] - moving.samples[0][0]), 0.05f);
}

TEST(Preprocess, ResamplesOtherCaptureRatesOntoThe200HzGrid) {
  const std::string d = testing::fresh_dir("rate");
  TrialCsv t;
  for (int k = 0; k * (1.0 / 120.0) <= 7.0; ++k) {
    t.t_s.push_back(k / 120.0);
    t.position_m.push_back(truth(k / 120.0));
  }
  write_set(d, {{{"a.csv", 1, "forward", 1, "sighted", false}, t}});
  const Dataset ds = load_dataset(d);
  ASSERT_EQ(ds.trials.size(), 1u);
  const auto warm = static_cast<std::size_t>(est::CausalFilter3().warmup_samples());
  for (std::size_t k = 0; k < ds.trials[0].positions_m.size(); k += 50) {
    const Vec3 want = truth(static_cast<double>(k + warm) * kDt);
    EXPECT_NEAR(ds.trials[0].positions_m[k][0], want[0], 2e-5);
  }
}

Dataset fake(int dyads, int trials_per_dyad) {
  Dataset ds;
  for (int d = 0; d < dyads; ++d) {
    for (int r = 0; r < trials_per_dyad; ++r) {
      TrialSamples t;
      t.dyad = 100 + d;
      t.samples.assign(300, est::Sample{static_cast<float>(d), 1, 2, 3, 4, 5});
      ds.trials.push_back(std::move(t));
    }
  }
  return ds;
}

TEST(Split, NeverPutsADyadInBothSetsAndIsSeeded) {
  const Dataset ds = fake(20, 5);
  std::set<std::vector<int>> distinct;
  for (std::uint64_t seed = 0; seed < 30; ++seed) {
    const Split s = split_by_dyad(ds, seed, 0.75);
    EXPECT_EQ(s.train_dyads.size(), 15u);
    EXPECT_EQ(s.val_dyads.size(), 5u);
    EXPECT_EQ(s.train.size() + s.val.size(), ds.trials.size());
    std::set<int> train_dyads, val_dyads;
    for (std::size_t i : s.train) train_dyads.insert(ds.trials[i].dyad);
    for (std::size_t i : s.val) val_dyads.insert(ds.trials[i].dyad);
    for (int d : val_dyads) EXPECT_EQ(train_dyads.count(d), 0u) << "dyad " << d << " in both";
    EXPECT_EQ(train_dyads.size(), 15u);
    EXPECT_EQ(split_by_dyad(ds, seed, 0.75).val_dyads, s.val_dyads);
    distinct.insert(s.val_dyads);
  }
  EXPECT_GT(distinct.size(), 20u);
  // Tiny sets still get one dyad on each side.
  const Split two = split_by_dyad(fake(2, 1), 3, 0.75);
  EXPECT_EQ(two.train_dyads.size(), 1u);
  EXPECT_EQ(two.val_dyads.size(), 1u);
}

TEST(Split, TestDyadsAreFixedByTheManifestNotByTheSeed) {
  Dataset ds = fake(20, 3);
  for (auto& t : ds.trials) t.test = t.dyad >= 116;
  for (std::uint64_t seed = 0; seed < 30; ++seed) {
    const Split s = split_by_dyad(ds, seed, 0.75);
    EXPECT_EQ(s.test_dyads, (std::vector<int>{116, 117, 118, 119}));
    EXPECT_EQ(s.train_dyads.size(), 12u);
    EXPECT_EQ(s.val_dyads.size(), 4u);
    EXPECT_EQ(s.train.size() + s.val.size() + s.test.size(), ds.trials.size());
    for (std::size_t i : s.train) EXPECT_FALSE(ds.trials[i].test);
    for (std::size_t i : s.val) EXPECT_FALSE(ds.trials[i].test);
    for (std::size_t i : s.test) EXPECT_TRUE(ds.trials[i].test);
  }
  // A dyad with trials on both sides would leak: refused, naming the dyad.
  ds.trials[0].test = true;
  try {
    split_by_dyad(ds, 1, 0.75);
    ADD_FAILURE() << "expected DataError";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("dyad 100 has test and dev trials"), std::string::npos) << e.what();
  }
}

TEST(Split, TestTrialsAreLoadedOnlyWhenAskedFor) {
  const std::string d = testing::fresh_dir("test-split");
  ManifestRow dev{"a.csv", 1, "forward", 1, "sighted", false};
  ManifestRow test{"b.csv", 2, "forward", 1, "sighted", false};
  test.test = true;
  write_set(d, {{dev, clean_trial(7.0)}, {test, clean_trial(7.0)}});
  const Dataset train_view = load_dataset(d);  // what training and every choice sees
  ASSERT_EQ(train_view.trials.size(), 1u);
  EXPECT_EQ(train_view.trials[0].dyad, 1);
  EXPECT_EQ(train_view.held_out_test, 1);
  PreprocessOptions eval_opt;
  eval_opt.include_test = true;
  const Dataset eval_view = load_dataset(d, eval_opt);
  ASSERT_EQ(eval_view.trials.size(), 2u);
  EXPECT_TRUE(eval_view.trials[1].test);
  // Only test trials: nothing to train on.
  write_set(d, {{test, clean_trial(7.0)}});
  EXPECT_THROW(load_dataset(d), DataError);
}

TEST(Scaler, UsesOnlyTheGivenTrials) {
  const Dataset ds = fake(4, 1);  // channel 0 = dyad index 0..3, others constant
  const est::Scaler a = fit_scaler(ds, {0, 1});
  EXPECT_FLOAT_EQ(a.mean[0], 0.5f);
  EXPECT_FLOAT_EQ(a.std[0], 0.5f);
  EXPECT_FLOAT_EQ(a.mean[3], 3.0f);
  EXPECT_FLOAT_EQ(a.std[3], 1.0f);  // no spread -> 1, never 0
  const est::Scaler b = fit_scaler(ds, {2, 3});
  EXPECT_FLOAT_EQ(b.mean[0], 2.5f);
}

TEST(Windows, IndexCoversEveryFullWindowOnce) {
  const Dataset ds = fake(2, 1);  // 300 samples each
  const auto w = index_windows(ds, {0, 1}, 50, 1);
  EXPECT_EQ(w.size(), 2u * (300 - 150 - 50 + 1));
  EXPECT_EQ(w.back().trial, 1u);
  EXPECT_EQ(w.back().start, 100u);
  EXPECT_EQ(index_windows(ds, {0}, 100, 10).size(), 6u);  // starts 0, 10, ..., 50
  EXPECT_EQ(sample_series(ds, {1})[0].size(), 300u);
}

}  // namespace
}  // namespace tandem::data
