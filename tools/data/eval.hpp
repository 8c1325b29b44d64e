#pragma once
// Offline evaluation of the RUNTIME predictors (the very classes the controller runs: float MLP
// with layer-1 reuse, fixed-point MLP with carry, poly-8, constant velocity) and of the
// engineer's baselines (kBaselineNames) on the windows of a dataset, horizons 1..100. Each
// trial is streamed sample by sample through every predictor, as on the robot; every
// `stride`-th full window is predicted and scored against the samples that follow it. Targets
// always come from the noise-free positions; a "_noise" set adds white noise to the positions
// before the causal filter, i.e. only the predictors' inputs are noisy.
// Two targets (EvalOptions::true_targets): the causal filter's velocity of the following
// samples (what the robot measures, ~30 ms late; "mse") and the true velocity
// (TrialSamples::velocity_true_mps: exact for synthetic trials, a zero-phase filtered velocity
// for recordings; "mse_true"), both for the very same predictions.
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "estimator/model_file.hpp"
#include "estimator/predictor.hpp"
#include "tools/data/baseline_fit.hpp"
#include "tools/data/dataset.hpp"

namespace tandem::data {

inline constexpr int kPredictors = 4;
inline constexpr std::array<const char*, kPredictors> kPredictorNames = {"mlp_float", "mlp_fixed",
                                                                         "poly8", "const_vel"};
// The engineer's baselines (issue 11): constant acceleration, Kalman filters with constant-
// velocity and constant-acceleration models, and the polynomial whose degree and span were
// chosen (tools/data/baseline_fit.hpp). Their free parameters are fitted on the training dyads,
// once on clean and once on noisy training inputs: the clean fit drives the clean sets, the
// noisy fit the *_noise sets (a filter tuned to clean inputs is not what an engineer would run
// on noisy ones). With `whole` there are no training dyads: EvalOptions::whole_baselines.
inline constexpr int kBaselines = 4;
inline constexpr std::array<const char*, kBaselines> kBaselineNames = {"const_accel", "kalman_cv",
                                                                       "kalman_ca", "poly_fit"};
// The optional row for the predictor exactly as the firmware builds it from a config (with its
// run-time guard): it is asked for a kHorizon prediction after every sample, as the tick does,
// and for kMaxHorizon on the scored windows, so whatever it learns online it learns from the
// same stream the robot would give it.
inline constexpr const char* kRuntimeName = "runtime";
// Called once per worker thread; must be safe to call concurrently.
using RuntimeFactory = std::function<std::shared_ptr<est::Predictor>()>;

struct EvalOptions {
  int stride = 10;             // score every stride-th window (1 = every window)
  int threads = 2;
  // Encoder/odometry-level noise: per-axis white noise on the handle position before the filter.
  double noise_m = 0.001;
  std::uint64_t noise_seed = 1;
  std::uint64_t split_seed = 1;  // must match `tandem-lab train --split-seed`
  bool whole = false;            // one set "all" (+ "all_noise") instead of train/val/val_noise
  RuntimeFactory runtime;        // empty = no runtime row
  // Only these sets (names as in the result, e.g. {"test", "test_noise"}); empty = every set.
  std::vector<std::string> only_sets;
  FitOptions fit;                  // its `threads` is replaced by `threads`
  BaselineParams whole_baselines;  // with `whole`: nothing to fit on, these are used as given
  // Also score against TrialSamples::velocity_true_mps (SetResult::true_target). Off by default
  // so library callers get exactly the earlier result; `tandem-lab eval` turns it on.
  bool true_targets = false;
};

// The curves of a set against the true velocity, in SetResult's layout.
struct TrueTargetResult {
  std::array<std::array<double, est::kMaxHorizon>, kPredictors> mse{};
  std::array<std::array<double, est::kMaxHorizon>, kBaselines> baseline_mse{};
  std::optional<std::array<double, est::kMaxHorizon>> runtime_mse;
  std::size_t exact_trials = 0;       // trial segments with the motion's exact velocity
  std::size_t zero_phase_trials = 0;  // segments scored against zero_phase_velocity()
};

struct SetResult {
  std::string name;
  std::size_t windows = 0;
  // mse[p][h-1]: mean over windows and the three velocity channels, (m/s)^2.
  std::array<std::array<double, est::kMaxHorizon>, kPredictors> mse{};
  std::array<std::array<double, est::kMaxHorizon>, kBaselines> baseline_mse{};  // kBaselineNames
  std::optional<std::array<double, est::kMaxHorizon>> runtime_mse;  // with EvalOptions::runtime
  std::optional<TrueTargetResult> true_target;  // with EvalOptions::true_targets
};

// The parameters a set of baselines ran with and, unless `whole`, the training fit they came from.
struct BaselineChoice {
  BaselineParams params;
  std::optional<BaselineFit> fit;
};

struct EvalResult {
  std::vector<SetResult> sets;
  std::vector<int> train_dyads, val_dyads, test_dyads;  // empty with `whole`
  BaselineChoice clean, noisy;                          // for the clean and the *_noise sets
};

// (set name, windows done, windows total) after each trial.
using EvalProgress = std::function<void(const std::string&, std::size_t, std::size_t)>;

// Every evaluated row of a set, in output order: kPredictorNames, kBaselineNames, then
// kRuntimeName if present.
std::vector<std::pair<const char*, const std::array<double, est::kMaxHorizon>*>> curves(const SetResult& s);
// The same rows against the true velocity (empty without SetResult::true_target).
std::vector<std::pair<const char*, const std::array<double, est::kMaxHorizon>*>> curves_true(
    const SetResult& s);

// Sets train, val, val_noise and, when the dataset was loaded with include_test and has test
// trials, test and test_noise. Throws DataError when the model cannot drive a predictor.
EvalResult evaluate(const Dataset& dataset, const est::ModelFile& model, const EvalOptions& options,
                    const EvalProgress& progress = {});

// {"<set>": {"<predictor>": {"mse": [100 numbers]}}, ..., "baseline_fit": {...}}, sets and
// predictors in a fixed order (kPredictorNames, kBaselineNames, then "runtime" when evaluated).
// "baseline_fit": {"clean"|"noisy": {"fitted": 0|1, "windows": N, "kalman_cv": {"q_psd",
// "r_var_mps2", "q_over_r", "fit_mse"}, "kalman_ca": {...}, "poly_fit": {"degree",
// "span_samples", "fit_mse"}}, "train_dyads": [...]}; fit_mse is the training criterion (mean
// velocity MSE over h 1..50), absent when not fitted.
// With true targets every predictor also has "mse_true": [100 numbers] after "mse", and a key
// "true_target": {"<set>": {"exact_trials": N, "zero_phase_trials": M}} follows the last set;
// without them the text is exactly as before.
std::string results_json(const EvalResult& result);

// A 50-step float-MLP prediction started every `every_s` seconds along one trial.
struct PredictionTrace {
  std::string file, task;
  std::vector<est::Sample> measured;      // the trial's clean samples
  std::vector<std::size_t> starts;        // index of the newest input sample of each prediction
  std::vector<est::Prediction> predicted; // rows 0..kHorizon-1 used
};
PredictionTrace trace_predictions(const TrialSamples& trial, const est::ModelFile& model,
                                  double every_s = 1.0);

// results.json, mse_<set>.csv (and mse_true_<set>.csv with true targets), predictions.csv, and (if
// gnuplot runs) mse_vs_horizon.png and predictions.png in out_dir. Returns a note on the plots (""
// when they were made).
std::string write_outputs(const std::string& out_dir, const EvalResult& result,
                          const PredictionTrace& trace);

}  // namespace tandem::data
