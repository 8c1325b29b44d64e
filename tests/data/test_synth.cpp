#include "tools/data/synth.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "data/support_tmpdir.hpp"
#include "tools/data/dataset.hpp"
#include "tools/data/motion_stats.hpp"

namespace tandem::data {
namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(Synth, DeterministicForASeed) {
  SynthOptions o;
  o.dyads = 2;
  o.reps = 1;
  o.test_dyads = 0;
  const std::string a = testing::fresh_dir("synth-a"), b = testing::fresh_dir("synth-b"),
                    c = testing::fresh_dir("synth-c");
  synth_dataset(a, o);
  synth_dataset(b, o);
  o.seed = 2;
  synth_dataset(c, o);
  const std::string m = slurp(a + "/manifest.csv");
  EXPECT_EQ(m, slurp(b + "/manifest.csv"));
  for (const auto& row : read_manifest(a + "/manifest.csv")) {
    const std::string x = slurp(a + "/" + row.file);
    ASSERT_FALSE(x.empty());
    EXPECT_EQ(x, slurp(b + "/" + row.file)) << row.file;
    EXPECT_NE(x, slurp(c + "/" + row.file)) << row.file;
  }
}

TEST(Synth, StudyShapeAndLoadableOutput) {
  SynthOptions o;
  o.dyads = 2;
  o.reps = 2;
  o.test_dyads = 0;
  const std::string d = testing::fresh_dir("synth-shape");
  const SynthSummary s = synth_dataset(d, o);
  EXPECT_EQ(s.trials, 2 * 12 * 2);
  const auto rows = read_manifest(d + "/manifest.csv");
  ASSERT_EQ(rows.size(), 48u);
  int blind = 0;
  std::set<std::string> tasks;
  for (const auto& r : rows) {
    blind += r.follower == "blindfolded" ? 1 : 0;
    tasks.insert(r.task);
  }
  EXPECT_EQ(blind, 24);
  EXPECT_EQ(tasks.size(), 12u);
  const Dataset ds = load_dataset(d);
  EXPECT_GT(ds.total_samples(), 48u * 1500u);
  EXPECT_EQ(ds.dropped_bad, s.bad);
  // Motion model v5 is calibrated on real motion (docs/results.md, "Motion model v5"): power
  // above 1 Hz and the normalized constant-velocity error growth of real hand-moved objects and
  // walking. Two dyads scatter (this study: 1-2 Hz 0.10, 2-4 Hz 0.022, h=20 0.093, h=50 0.36;
  // the 20-dyad study: 0.049, 0.012, 0.053, 0.21), so the bounds are wide; v4 on this same
  // 2-dyad study (1-2 Hz 0.021, 2-4 Hz 0.0005, h=20 0.037) fails three of them.
  std::vector<std::size_t> all(ds.trials.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  const MotionStats m = motion_stats(filtered_series(ds, all));
  EXPECT_GT(m.horizontal_bands.fraction[2], 0.03);
  EXPECT_LT(m.horizontal_bands.fraction[2], 0.15);
  EXPECT_GT(m.horizontal_bands.fraction[3], 0.004);
  EXPECT_LT(m.horizontal_bands.fraction[3], 0.05);
  EXPECT_GT(m.cv_normalized[19], 0.05);
  EXPECT_LT(m.cv_normalized[19], 0.15);
  EXPECT_GT(m.cv_normalized[49], 0.15);
  EXPECT_LT(m.cv_normalized[49], 0.5);
  // A table carry stays a walk: speeds of the study's setting, not of a run.
  EXPECT_LT(m.horizontal.p99, 1.4);
  EXPECT_GT(m.horizontal.p90, 0.3);
}

TEST(Synth, LastDyadsAreTheHeldOutTestSet) {
  SynthOptions o;
  o.dyads = 5;
  o.reps = 1;
  o.test_dyads = 2;
  const std::string d = testing::fresh_dir("synth-test-split");
  const SynthSummary s = synth_dataset(d, o);
  EXPECT_EQ(s.test, 2 * 12);
  for (const auto& r : read_manifest(d + "/manifest.csv")) EXPECT_EQ(r.test, r.dyad >= 3) << r.file;
  const Dataset ds = load_dataset(d);
  for (const auto& t : ds.trials) EXPECT_LT(t.dyad, 3);
  EXPECT_EQ(ds.held_out_test, 24);
  o.test_dyads = 4;  // would leave one development dyad
  EXPECT_THROW(synth_dataset(d, o), DataError);
}

TEST(Synth, CaptureNoiseGapsAndBadFlagAsSpecified) {
  SynthOptions o;
  int bad = 0, n = 0;
  for (int dyad = 0; dyad < 4; ++dyad) {
    for (int task = 0; task < 12; ++task) {
      const SynthTrial t = synth_trial(o, dyad, task, 0);
      ++n;
      // Residual against the model where no frame was dropped or repeated.
      double sq = 0;
      int m = 0;
      for (std::size_t k = 1; k < t.csv.t_s.size(); ++k) {
        if (t.csv.position_m[k] == t.csv.position_m[k - 1]) continue;
        const sim::TablePose q = sim::pose_at(t.plan, t.csv.t_s[k]);
        sq += std::pow(t.csv.position_m[k][0] - q.x_m, 2);
        ++m;
      }
      const double sd = std::sqrt(sq / m);
      EXPECT_GE(sd, 0.9 * o.noise_min_m);
      EXPECT_LE(sd, 1.1 * o.noise_max_m);
      const auto frames = static_cast<double>(std::floor(t.plan.duration_s * o.rate_hz) + 1);
      EXPECT_EQ(t.row.bad, t.missing_frames > o.bad_missing_fraction * frames);
      for (std::size_t k = 1; k < t.csv.t_s.size(); ++k) ASSERT_GT(t.csv.t_s[k], t.csv.t_s[k - 1]);
      bad += t.row.bad ? 1 : 0;
    }
  }
  EXPECT_LT(bad, n / 4);  // bad trials are the exception
}

}  // namespace
}  // namespace tandem::data
