#include "tools/data/synth.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "data/support_tmpdir.hpp"
#include "tools/data/dataset.hpp"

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
