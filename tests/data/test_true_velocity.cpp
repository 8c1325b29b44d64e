// The "true" velocity targets (issue 11, item 4): the exact velocity synth writes and the
// loader carries, the zero-phase velocity of trials without it, and eval scoring both.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include "data/support_tmpdir.hpp"
#include "estimator/causal_filter.hpp"
#include "estimator/reference_model.hpp"
#include "tools/data/csv.hpp"
#include "tools/data/dataset.hpp"
#include "tools/data/eval.hpp"
#include "tools/data/synth.hpp"

namespace tandem::data {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDt = est::kSamplePeriodS;

TEST(TrueVelocityCsv, ColumnsRoundTripAndAreOptional) {
  const std::string d = testing::fresh_dir("truev-csv");
  TrialCsv c;
  c.t_s = {0.0, 0.005, 0.01};
  c.position_m = {{1, 2, 3}, {1.001, 2, 3}, {1.002, 2, 3}};
  c.velocity_true_mps = {{0.2, -0.1234567, 0}, {0.2, 0, 1e-7}, {0.2, 3.5, -2}};
  write_trial_csv(d + "/with.csv", c);
  const TrialCsv r = read_trial_csv(d + "/with.csv");
  ASSERT_EQ(r.velocity_true_mps.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    for (std::size_t a = 0; a < 3; ++a)
      EXPECT_NEAR(r.velocity_true_mps[k][a], c.velocity_true_mps[k][a], 5e-8);
  }
  // Without velocities the file is the plain format, and a plain file reads with none.
  c.velocity_true_mps.clear();
  write_trial_csv(d + "/plain.csv", c);
  EXPECT_TRUE(read_trial_csv(d + "/plain.csv").velocity_true_mps.empty());
  testing::write_text(d + "/old.csv", "t_s,x_m,y_m,z_m\n0,1,2,3\n0.005,1,2,3.1\n");
  const TrialCsv old = read_trial_csv(d + "/old.csv");
  EXPECT_EQ(old.t_s.size(), 2u);
  EXPECT_TRUE(old.velocity_true_mps.empty());
  // Some but not all three columns would be scored as a zero velocity: an error.
  testing::write_text(d + "/part.csv", "t_s,x_m,y_m,z_m,vx_true_mps\n0,1,2,3,0.5\n");
  try {
    read_trial_csv(d + "/part.csv");
    FAIL() << "partial true-velocity columns accepted";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("expected all three or none"), std::string::npos)
        << e.what();
  }
}

// Synth's columns are the generator's own velocity at each row's time, and that velocity is the
// derivative of the generator's position (central difference of the closed-form position).
TEST(TrueVelocitySynth, ColumnsAreTheGeneratorsAnalyticDerivative) {
  SynthOptions o;
  o.dyads = 2;
  o.test_dyads = 0;
  for (int task : {0, 6, 11}) {
    const SynthTrial t = synth_trial(o, 1, task, 0);
    ASSERT_EQ(t.csv.velocity_true_mps.size(), t.csv.t_s.size());
    double worst = 0;
    for (std::size_t k = 0; k < t.csv.t_s.size(); ++k) {
      const double time = t.csv.t_s[k];
      const double h = 1e-5;
      const sim::TablePose a = sim::pose_at(t.plan, time - h), b = sim::pose_at(t.plan, time + h);
      const Vec3 fd = {(b.x_m - a.x_m) / (2 * h), (b.y_m - a.y_m) / (2 * h),
                       (b.z_m - a.z_m) / (2 * h)};
      for (std::size_t c = 0; c < 3; ++c)
        worst = std::max(worst, std::abs(t.csv.velocity_true_mps[k][c] - fd[c]));
    }
    EXPECT_LT(worst, 1e-5) << "task " << task;
  }
}

std::vector<Vec3> exact_velocity(const TrialSamples& trial, const SynthOptions& o) {
  sim::Task task{};
  EXPECT_TRUE(sim::parse_task(trial.task, task));
  const SynthTrial s = synth_trial(o, trial.dyad, static_cast<int>(task), trial.rep - 1);
  std::vector<Vec3> v;
  for (std::size_t k = 0; k < trial.samples.size(); ++k) {
    const sim::TablePose q = sim::pose_at(s.plan, trial.t0_s + static_cast<double>(k) * kDt);
    v.push_back({q.vx_mps, q.vy_mps, q.vz_mps});
  }
  return v;
}

double rms(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  double s = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    for (std::size_t c = 0; c < 3; ++c) s += (a[k][c] - b[k][c]) * (a[k][c] - b[k][c]);
  }
  return std::sqrt(s / (3.0 * static_cast<double>(a.size())));
}

// Without capture artefacts every grid sample is a written row: the loaded true velocity is the
// generator's, to the 7 written decimals, and it is aligned with the samples.
TEST(TrueVelocityDataset, SyntheticTargetsAreTheExactVelocityOfEachSample) {
  SynthOptions o;
  o.dyads = 2;
  o.reps = 1;
  o.test_dyads = 0;
  o.repeat_prob = 0;
  o.occlusion_per_s = 0;
  const std::string dir = testing::fresh_dir("truev-ds");
  synth_dataset(dir, o);
  const Dataset ds = load_dataset(dir);
  ASSERT_FALSE(ds.trials.empty());
  for (std::size_t i = 0; i < ds.trials.size(); i += 5) {
    const TrialSamples& t = ds.trials[i];
    ASSERT_TRUE(t.velocity_true_exact);
    ASSERT_EQ(t.velocity_true_mps.size(), t.samples.size());
    const std::vector<Vec3> want = exact_velocity(t, o);
    double worst = 0;
    for (std::size_t k = 0; k < want.size(); ++k) {
      for (std::size_t c = 0; c < 3; ++c)
        worst = std::max(worst, std::abs(t.velocity_true_mps[k][c] - want[k][c]));
    }
    EXPECT_LT(worst, 1e-6) << t.file;
  }
}

// x: 1 Hz sinusoid, y: 0.5 Hz with a phase, z: a ramp, sampled at 200 Hz for 6 s.
std::vector<Vec3> sinusoid(std::vector<Vec3>& velocity) {
  std::vector<Vec3> p;
  velocity.clear();
  for (int k = 0; k < 1200; ++k) {
    const double t = k * kDt;
    p.push_back({0.1 * std::sin(2 * kPi * t), 0.05 * std::sin(kPi * t + 0.3), 0.02 * t});
    velocity.push_back(
        {0.2 * kPi * std::cos(2 * kPi * t), 0.05 * kPi * std::cos(kPi * t + 0.3), 0.02});
  }
  return p;
}

// The shift (in samples, 0..20) that best aligns `est` with `truth` delayed by it.
int best_lag(const std::vector<Vec3>& est, const std::vector<Vec3>& truth) {
  int best = 0;
  double best_err = 1e300;
  for (int lag = 0; lag <= 20; ++lag) {
    double e = 0;
    for (std::size_t k = 200; k + 200 < est.size(); ++k) {
      const double d = est[k][0] - truth[k - static_cast<std::size_t>(lag)][0];
      e += d * d;
    }
    if (e < best_err) best_err = e, best = lag;
  }
  return best;
}

TEST(TrueVelocityZeroPhase, MatchesTheDerivativeWithoutTheCausalFiltersLag) {
  std::vector<Vec3> truth;
  const std::vector<Vec3> p = sinusoid(truth);
  const est::CausalFilterConfig cfg;
  const std::vector<Vec3> zp = zero_phase_velocity(p, cfg.position_cutoff_hz, kDt);
  ASSERT_EQ(zp.size(), p.size());
  std::vector<Vec3> causal;
  for (const est::Sample& s : filter_positions(p, cfg)) causal.push_back({s[0], s[1], s[2]});
  double worst_zp = 0, worst_causal = 0, worst_edge = 0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    for (std::size_t c = 0; c < 3; ++c) {
      const bool interior = k >= 100 && k + 100 < p.size();
      double& worst = interior ? worst_zp : worst_edge;
      worst = std::max(worst, std::abs(zp[k][c] - truth[k][c]));
      if (k >= 100) worst_causal = std::max(worst_causal, std::abs(causal[k][c] - truth[k][c]));
    }
  }
  // 0.63 m/s peak: amplitude errors of |H|^2 and of the central difference are ~4e-4 relative.
  EXPECT_LT(worst_zp, 1e-3);
  // The reflected ends cost little: no start-up or end transient worth the name.
  EXPECT_LT(worst_edge, 5e-3);
  // The causal filter's 30.5 ms lag: ~0.63 * 2 pi * 0.0305 = 0.12 m/s on the 1 Hz axis.
  EXPECT_GT(worst_causal, 0.1);
  EXPECT_EQ(best_lag(zp, truth), 0);
  EXPECT_EQ(best_lag(causal, truth), 6);  // 30.5 ms at 5 ms per sample
  // A ramp is reproduced exactly (point reflection continues it), ends included.
  for (const Vec3& v : zp) EXPECT_NEAR(v[2], 0.02, 1e-9);
}

class TrueVelocityEval : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    opt_ = new SynthOptions();
    opt_->dyads = 2;
    opt_->reps = 1;
    opt_->test_dyads = 0;
    with_ = new std::string(testing::fresh_dir("truev-eval-new"));
    old_ = new std::string(testing::fresh_dir("truev-eval-old"));
    synth_dataset(*with_, *opt_);
    SynthOptions plain = *opt_;
    plain.write_true_velocity = false;  // the files of earlier versions
    synth_dataset(*old_, plain);
    ds_with_ = new Dataset(load_dataset(*with_));
    ds_old_ = new Dataset(load_dataset(*old_));
    for (Dataset* d : {ds_with_, ds_old_}) {
      std::vector<TrialSamples> keep;
      for (std::size_t i = 0; i < d->trials.size(); i += 4) keep.push_back(d->trials[i]);
      d->trials = std::move(keep);
    }
    model_ = new est::ModelFile(est::make_reference_model({}));
  }
  static void TearDownTestSuite() {
    delete ds_with_;
    delete ds_old_;
    delete model_;
    delete with_;
    delete old_;
    delete opt_;
  }
  static SynthOptions* opt_;
  static std::string *with_, *old_;
  static Dataset *ds_with_, *ds_old_;
  static est::ModelFile* model_;
};
SynthOptions* TrueVelocityEval::opt_ = nullptr;
std::string* TrueVelocityEval::with_ = nullptr;
std::string* TrueVelocityEval::old_ = nullptr;
Dataset* TrueVelocityEval::ds_with_ = nullptr;
Dataset* TrueVelocityEval::ds_old_ = nullptr;
est::ModelFile* TrueVelocityEval::model_ = nullptr;

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// Old files load as before (same grid, same samples) and get the zero-phase target; on clean
// synthetic data that target is much closer to the exact velocity than the causal filter is.
TEST_F(TrueVelocityEval, OldFilesLoadAsBeforeWithAZeroPhaseTarget) {
  ASSERT_EQ(ds_with_->trials.size(), ds_old_->trials.size());
  for (std::size_t i = 0; i < ds_old_->trials.size(); ++i) {
    const TrialSamples &a = ds_with_->trials[i], &b = ds_old_->trials[i];
    EXPECT_TRUE(a.velocity_true_exact);
    EXPECT_FALSE(b.velocity_true_exact);
    ASSERT_EQ(b.velocity_true_mps.size(), b.samples.size());
    EXPECT_EQ(a.positions_m, b.positions_m);
    EXPECT_EQ(a.samples, b.samples);
    std::vector<Vec3> causal;
    for (const est::Sample& s : b.samples) causal.push_back({s[0], s[1], s[2]});
    const double zp = rms(b.velocity_true_mps, a.velocity_true_mps),
                 filt = rms(causal, a.velocity_true_mps);
    EXPECT_LT(zp, 0.25 * filt) << b.file << ": zero-phase rms " << zp << ", causal " << filt;
  }
}

TEST_F(TrueVelocityEval, ReportsBothTargetsAndLeavesTheFilteredOneUnchanged) {
  EvalOptions o;
  o.stride = 80;
  const EvalResult plain = evaluate(*ds_with_, *model_, o);
  o.true_targets = true;
  const EvalResult both = evaluate(*ds_with_, *model_, o);
  const EvalResult old = evaluate(*ds_old_, *model_, o);
  ASSERT_EQ(plain.sets.size(), both.sets.size());
  for (std::size_t i = 0; i < both.sets.size(); ++i) {
    const SetResult &p = plain.sets[i], &b = both.sets[i], &ol = old.sets[i];
    EXPECT_FALSE(p.true_target.has_value());
    ASSERT_TRUE(b.true_target.has_value());
    ASSERT_TRUE(ol.true_target.has_value());
    // The filtered target is untouched, for new and old files alike.
    EXPECT_EQ(p.mse, b.mse);
    EXPECT_EQ(p.baseline_mse, b.baseline_mse);
    EXPECT_EQ(b.mse, ol.mse);
    EXPECT_GT(b.true_target->exact_trials, 0u);
    EXPECT_EQ(b.true_target->zero_phase_trials, 0u);
    EXPECT_EQ(ol.true_target->exact_trials, 0u);
    EXPECT_EQ(ol.true_target->zero_phase_trials, b.true_target->exact_trials);
    // Constant velocity repeats a 30 ms old filtered velocity: on clean inputs, one step ahead
    // it is close to the next filtered sample but not to the true velocity.
    if (b.name.find("_noise") == std::string::npos) {
      EXPECT_GT(b.true_target->mse[3][0], 10.0 * b.mse[3][0]) << b.name;
    }
    ASSERT_EQ(curves_true(b).size(), curves(b).size());
  }
  const std::string json_plain = results_json(plain), json = results_json(both);
  EXPECT_EQ(json_plain.find("mse_true"), std::string::npos);
  EXPECT_EQ(json_plain.find("true_target"), std::string::npos);
  const std::size_t rows = both.sets.size() * curves(both.sets[0]).size();
  EXPECT_EQ(count(json, "\"mse_true\": ["), rows);
  EXPECT_EQ(count(json, "\"mse\": ["), rows);
  EXPECT_NE(json.find("\"true_target\": {\n  \"train\": {\"exact_trials\": "), std::string::npos)
      << json.substr(json.find("true_target"));
  EXPECT_NE(results_json(old).find("\"zero_phase_trials\": " +
                                   std::to_string(old.sets[0].true_target->zero_phase_trials)),
            std::string::npos);
  // Every key of the plain file is still there with the same value: it is a prefix-by-prefix
  // subset, i.e. removing the added arrays and block gives the plain text back.
  std::string stripped = json;
  for (std::size_t at = stripped.find("], \"mse_true\": ["); at != std::string::npos;
       at = stripped.find("], \"mse_true\": [", at)) {
    const std::size_t end = stripped.find(']', at + 1);
    stripped.erase(at, end - at);
  }
  const std::size_t block = stripped.find(",\n \"true_target\"");
  ASSERT_NE(block, std::string::npos);
  stripped.erase(block, stripped.find(",\n \"baseline_fit\"") - block);
  EXPECT_EQ(stripped, json_plain);
  const std::string out = testing::fresh_dir("truev-eval-out");
  write_outputs(out, both, trace_predictions(ds_with_->trials[0], *model_));
  EXPECT_FALSE(read_trial_csv(*with_ + "/" + ds_with_->trials[0].file).velocity_true_mps.empty());
  std::ifstream csv(out + "/mse_true_train.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("horizon,mlp_float,", 0), 0u) << header;
}

}  // namespace
}  // namespace tandem::data
