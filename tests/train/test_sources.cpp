// Several weighted training sources: --data parsing, the per-source split with held-out dyads,
// sampling shares by weight (not by window count), the weighted linear fit and scaler, and a
// checkpoint that refuses a resume with other sources.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "tools/train/linear_init.hpp"
#include "tools/train/sources.hpp"
#include "tools/train/trainer.hpp"
#include "tools/train/windows.hpp"

namespace tandem::train {
namespace {

// A trial whose velocity channels all equal `value` plus a small ripple (non-constant, so the
// scaler and the linear fit have spread), accelerations the ripple's derivative.
Series trial(float value, int samples, double freq_hz = 0.7) {
  Series s(static_cast<std::size_t>(samples));
  for (int i = 0; i < samples; ++i) {
    const double t = i * est::kSamplePeriodS;
    const double w = 6.283185307179586 * freq_hz;
    for (std::size_t c = 0; c < 3; ++c) {
      s[static_cast<std::size_t>(i)][c] = value + static_cast<float>(0.1 * std::sin(w * t + static_cast<double>(c)));
      s[static_cast<std::size_t>(i)][c + 3] = static_cast<float>(0.1 * w * std::cos(w * t + static_cast<double>(c)));
    }
  }
  return s;
}

TEST(Sources, DataSyntaxAndErrorsNameTheOptionAndValue) {
  SourceSpec s;
  std::string err;
  ASSERT_TRUE(parse_source("--data", "/tmp/synth", s, err)) << err;
  EXPECT_EQ(s.dir, "/tmp/synth");
  EXPECT_EQ(s.weight, 1.0);
  ASSERT_TRUE(parse_source("--data", "/tmp/a:b:0.25", s, err)) << err;
  EXPECT_EQ(s.dir, "/tmp/a:b");  // the last ':' splits
  EXPECT_EQ(s.weight, 0.25);
  for (const char* bad : {"real:0", "real:-1", "real:abc", "real:", "real:inf", "real:nan", "real:1e999",
                          ":2", "real:2x"}) {
    err.clear();
    EXPECT_FALSE(parse_source("--data", bad, s, err)) << bad;
    EXPECT_NE(err.find("--data"), std::string::npos) << err;
    EXPECT_NE(err.find(std::string("'") + bad + "'"), std::string::npos) << err;
  }
  std::vector<int> d;
  ASSERT_TRUE(parse_dyad_list("--exclude-dyads", "0,4,10", d, err)) << err;
  EXPECT_EQ(d, (std::vector<int>{0, 4, 10}));
  for (const char* bad : {"", "3,", "x", "-1", "1,,2"}) {
    err.clear();
    EXPECT_FALSE(parse_dyad_list("--exclude-dyads", bad, d, err)) << bad;
    EXPECT_NE(err.find("--exclude-dyads"), std::string::npos) << err;
  }
}

// Six dyads, two trials each; every sample of dyad d has velocity d (ripple aside).
data::Dataset dyad_dataset() {
  data::Dataset ds;
  for (int d = 0; d < 6; ++d) {
    for (int r = 0; r < 2; ++r) {
      data::TrialSamples t;
      t.dyad = d;
      t.rep = r + 1;
      t.samples = trial(static_cast<float>(d), 300);
      ds.trials.push_back(t);
    }
  }
  return ds;
}

bool contains_dyad(const std::vector<Series>& set, int d) {
  for (const auto& s : set) {
    if (std::fabs(s[0][0] - static_cast<float>(d)) < 0.2f) return true;
  }
  return false;
}

TEST(Sources, HeldOutDyadIsNeverTrainedOrValidated) {
  const data::Dataset ds = dyad_dataset();
  for (int held = 0; held < 6; ++held) {
    SourceSpec spec;
    spec.exclude_dyads = {held};
    SourceSplit split;
    std::string err;
    ASSERT_TRUE(split_source(ds, spec, 1, 0.75, split, err)) << err;
    TrainData td;
    add_source(ds, split, 0, 0.0, 1, td);
    EXPECT_FALSE(contains_dyad(td.train, held)) << held;
    EXPECT_FALSE(contains_dyad(td.val, held)) << held;
    EXPECT_EQ(split.train_dyads.size() + split.val_dyads.size(), 5u);
    EXPECT_FALSE(split.val_dyads.empty());
    for (int d = 0; d < 6; ++d) {
      if (d != held) {
        EXPECT_TRUE(contains_dyad(td.train, d) || contains_dyad(td.val, d)) << d;
      }
    }
  }
  // Nothing excluded: exactly data::split_by_dyad (eval's split).
  SourceSplit plain;
  std::string err;
  ASSERT_TRUE(split_source(ds, SourceSpec{}, 7, 0.75, plain, err)) << err;
  const data::Split ref = data::split_by_dyad(ds, 7, 0.75);
  EXPECT_EQ(plain.train, ref.train);
  EXPECT_EQ(plain.val, ref.val);
  // Train-only: every remaining dyad trains.
  SourceSpec to;
  to.train_only = true;
  to.exclude_dyads = {2};
  SourceSplit s;
  ASSERT_TRUE(split_source(ds, to, 1, 0.75, s, err)) << err;
  EXPECT_EQ(s.train_dyads, (std::vector<int>{0, 1, 3, 4, 5}));
  EXPECT_TRUE(s.val.empty());
  // A dyad the source does not have is an error that names it.
  SourceSpec missing;
  missing.dir = "real/all";
  missing.exclude_dyads = {11};
  EXPECT_FALSE(split_source(ds, missing, 1, 0.75, s, err));
  EXPECT_NE(err.find("real/all"), std::string::npos) << err;
  EXPECT_NE(err.find("11"), std::string::npos) << err;
}

// Source 0: 30 trials, source 1: 2 trials of the same length, so 15x fewer windows.
struct TwoSources {
  std::vector<Series> trials;
  std::vector<int> source;
  long boundary = 0;  // flattened rows of source 0 (it comes first)
  TwoSources() {
    for (int i = 0; i < 32; ++i) {
      trials.push_back(trial(i < 30 ? 0.0f : 1.0f, 400));
      source.push_back(i < 30 ? 0 : 1);
    }
    boundary = 30 * 400;
  }
};

double share_of_source1(const WindowSet& w, const TwoSources& ts, int batches) {
  auto gen = at::detail::createCPUGenerator(5);
  long n1 = 0, n = 0;
  for (int b = 0; b < batches; ++b) {
    const auto starts = w.sample_starts(32, gen);
    n1 += (starts >= ts.boundary).sum().item<long>();
    n += starts.size(0);
  }
  return static_cast<double>(n1) / static_cast<double>(n);
}

TEST(Sources, WeightsSetTheSampledShareWhateverTheWindowCount) {
  const TwoSources ts;
  est::Scaler sc;
  sc.std.fill(1.0f);
  std::string err;
  WindowSet uniform;
  ASSERT_TRUE(uniform.build(ts.trials, sc, 51, "training", err)) << err;
  // Without sources: by window count, 2 of 32 trials.
  EXPECT_NEAR(share_of_source1(uniform, ts, 200), 2.0 / 32.0, 0.015);
  for (const double w1 : {0.5, 0.25, 0.9}) {
    WindowSet w;
    ASSERT_TRUE(w.build(ts.trials, sc, 51, "training", err)) << err;
    ASSERT_TRUE(w.set_sources(ts.source, {1.0 - w1, w1}, true, "training", err)) << err;
    EXPECT_EQ(w.source_windows(), (std::vector<long>{30 * (400 - 201 + 1), 2 * (400 - 201 + 1)}));
    EXPECT_NEAR(share_of_source1(w, ts, 200), w1, 0.025) << w1;  // 6400 draws: 4+ sigma
    // The metric's fixed windows follow the shares too.
    const auto fixed = w.fixed_starts(400, 3);
    const double f1 = static_cast<double>((fixed >= ts.boundary).sum().item<long>()) / static_cast<double>(fixed.size(0));
    EXPECT_NEAR(f1, w1, 0.01) << w1;
  }
  // A weighted source without a single window is an error in training, dropped in validation.
  std::vector<Series> short_one = ts.trials;
  short_one.back().resize(100);
  short_one[30].resize(100);
  WindowSet w;
  ASSERT_TRUE(w.build(short_one, sc, 51, "training", err)) << err;
  EXPECT_FALSE(w.set_sources(ts.source, {0.5, 0.5}, true, "training", err));
  EXPECT_NE(err.find("source 1"), std::string::npos) << err;
  ASSERT_TRUE(w.set_sources(ts.source, {0.5, 0.5}, false, "validation", err)) << err;
  EXPECT_EQ(share_of_source1(w, ts, 20), 0.0);
}

TEST(Sources, LinearFitAndScalerWeighBySourceShare) {
  const TwoSources ts;
  const std::vector<double> rw = row_weights_by_share(ts.trials, ts.source, {0.25, 0.75}, 5);
  double w0 = 0.0, w1 = 0.0;
  for (std::size_t i = 0; i < rw.size(); ++i) (ts.source[i] == 0 ? w0 : w1) += rw[i];
  EXPECT_NEAR(w1 / (w0 + w1), 0.75, 1e-12);
  // Weighted scaler: source means 0 and 1 count 1:3 whatever the sample counts.
  TrainData td;
  td.train = ts.trials;
  td.train_source = ts.source;
  td.source_share = {0.25, 0.75};
  const est::Scaler weighted = fit_weighted_scaler(td, ScalerFit::weighted);
  EXPECT_NEAR(weighted.mean[0], 0.75, 0.05);  // the ripple's mean aside
  const est::Scaler first = fit_weighted_scaler(td, ScalerFit::first);
  EXPECT_NEAR(first.mean[0], 0.0, 0.05);
  // Weighted least squares: weight 3 on source 1 is the same fit as source 1 three times over
  // (on noisy data, where the fit is not exact and the weights matter).
  std::vector<Series> noisy = ts.trials;
  std::mt19937_64 rng(11);
  for (auto& t : noisy)
    for (auto& x : t)
      for (auto& v : x) v += static_cast<float>(0.02 * (static_cast<double>(rng() >> 11) / 9007199254740992.0 - 0.5));
  std::vector<Series> tripled = noisy;
  std::vector<double> w3(noisy.size(), 1.0);
  for (std::size_t i = 30; i < 32; ++i) {
    w3[i] = 3.0;
    tripled.push_back(noisy[i]);
    tripled.push_back(noisy[i]);
  }
  LinearOneStep plain, weighted3, dup;
  std::string err;
  ASSERT_TRUE(fit_linear_one_step(noisy, {}, weighted, 5, 1e-3, plain, err)) << err;
  ASSERT_TRUE(fit_linear_one_step(noisy, {}, weighted, 5, 1e-3, weighted3, err, w3)) << err;
  ASSERT_TRUE(fit_linear_one_step(tripled, {}, weighted, 5, 1e-3, dup, err)) << err;
  double same = 0.0, moved = 0.0;
  for (std::size_t i = 0; i < plain.w.size(); ++i) {
    same = std::max(same, static_cast<double>(std::fabs(weighted3.w[i] - dup.w[i])));
    moved = std::max(moved, static_cast<double>(std::fabs(weighted3.w[i] - plain.w[i])));
  }
  EXPECT_LT(same, 1e-4);
  EXPECT_GT(moved, 100.0 * same);
  std::vector<double> wrong(3, 1.0);
  EXPECT_FALSE(fit_linear_one_step(ts.trials, {}, weighted, 5, 1e-3, plain, err, wrong));
  EXPECT_NE(err.find("trial weights"), std::string::npos) << err;
}

TEST(Sources, TrainsWithTwoSourcesAndResumeNeedsTheSameOnes) {
  const TwoSources ts;
  TrainData td;
  td.train = ts.trials;
  td.train_source = ts.source;
  td.source_share = {0.5, 0.5};
  td.val = {trial(0.0f, 400, 0.5), trial(1.0f, 400, 0.9)};
  td.val_source = {0, 1};
  td.scaler = fit_weighted_scaler(td, ScalerFit::weighted);
  TrainOptions o;
  o.seed = 3;
  o.threshold = 10.0;  // converge at once: this is about the set-up, not the fit
  o.min_stage_batches = 5;
  o.max_stage = 1;
  o.eval_windows = 32;
  o.progress = false;
  o.data_setup = describe_sources({SourceSpec{"synth", 0.5, false, {}}, SourceSpec{"real", 0.5, false, {3}}}, 1,
                                  ScalerFit::weighted);
  o.checkpoint_path = (std::filesystem::temp_directory_path() / "tandem_sources_test.ckpt").string();
  est::MlpWeights w;
  TrainReport r;
  std::string err;
  ASSERT_TRUE(train_mlp(td, o, w, r, err)) << err;
  EXPECT_EQ(r.stages_converged, 1);

  TrainOptions same = o;
  same.resume_path = o.checkpoint_path;
  same.checkpoint_path.clear();
  ASSERT_TRUE(train_mlp(td, same, w, r, err)) << err;
  TrainOptions other = same;
  other.data_setup = describe_sources({SourceSpec{"synth", 0.5, false, {}}, SourceSpec{"real", 0.5, false, {4}}},
                                      1, ScalerFit::weighted);
  EXPECT_FALSE(train_mlp(td, other, w, r, err));
  EXPECT_NE(err.find("field 'data'"), std::string::npos) << err;
  EXPECT_NE(err.find("exclude=4"), std::string::npos) << err;
  std::filesystem::remove(o.checkpoint_path);
}

}  // namespace
}  // namespace tandem::train
