#pragma once
// libtorch trainer for the intent MLP (900-100-100-100-6). This header is torch-free so that
// tandem-lab's command file compiles quickly; all torch code lives in tools/train/*.cpp.
#include <cstdint>
#include <string>
#include <vector>

#include "estimator/mlp_weights.hpp"
#include "estimator/types.hpp"

namespace tandem::train {

enum class Method : std::uint8_t { engel, rollout };
// Starting point of the weights: random, or the network as a persistence / constant-
// acceleration / least-squares linear one-step predictor plus small random units (see
// init_carriers in net.hpp and linear_init.hpp).
enum class Init : std::uint8_t { random, persistence, const_accel, linear };
// Training loss over a batch: the mean squared error (shipped) or the paper's summed squared
// error (over outputs and batch rows: batch * 6 times the mean).
enum class Loss : std::uint8_t { mean, sum };
// The paper's procedure continues past the controller's horizon; every stage needs windows
// with that many samples after their history, and stage k costs k forward passes per cached
// window, so the cap bounds both.
inline constexpr int kPaperMaxStage = 200;
// The first units of every hidden layer that carry a start's signal, + and - per channel
// (relu(y) - relu(-y) = y); init_carriers sets them, freeze_linear keeps them.
inline constexpr int kCarrierUnits = 2 * est::kChannels;

// One trial as the robot sees it: 6 channels (vx,vy,vz,ax,ay,az) at 200 Hz, SI units.
using Series = std::vector<est::Sample>;

// Train/validation trials (split by dyad elsewhere) and the z-score of the training dyads.
struct TrainData {
  std::vector<Series> train;
  std::vector<Series> val;
  est::Scaler scaler{};
  // Empty, or the training trials as noisier sensors would see them (same trials, same
  // lengths; data::noisy_samples): noise augmentation, see TrainOptions::noisy_fraction.
  std::vector<Series> train_noisy;
  // Several sources (tools/train/sources.hpp): the source of every train / val trial and each
  // source's share of the sampled windows (and of the linear start's fit and the metric's
  // windows), whatever its window count. Empty, or one source: uniform over all windows.
  std::vector<int> train_source, val_source;
  std::vector<double> source_share;
};

struct TrainOptions {
  Method method = Method::engel;
  std::uint64_t seed = 1;
  est::Activation activation = est::Activation::relu;
  Init init = Init::linear;
  // Share of training windows whose inputs (measured history, and the measured samples shifted
  // in during engel stages) come from train_noisy; targets are always the measured samples.
  // Ignored when train_noisy is empty. The linear init's fit always uses both copies 1:1
  // whatever this says (a closed-form fit has no batches to mix).
  double noisy_fraction = 0.5;
  double input_noise_mm = 0.0;     // what train_noisy was made with: recorded, checked on resume
  // Keep the carrier units (the persistence / linear start) fixed; only the other units train
  // (the output bias stays free). Zero gradients keep Adam's moments, and so the carriers, at 0
  // change as long as every step since the start was frozen (resume checks that).
  bool freeze_linear = false;
  int linear_stride = 5;           // linear init: every N-th training window
  double linear_ridge = 1e-3;      // linear init: ridge relative to the mean diagonal
  double learning_rate = 1e-3;
  int batch = 32;                  // the paper's batch size
  int threads = 1;                 // fixed so runs repeat bit for bit
  // Convergence (both methods start with this one-step phase): the validation-batch MSE (z
  // units, all 6 channels) below `threshold` for `consecutive` batches in a row.
  double threshold = 0.01;
  int consecutive = 5;
  long min_stage_batches = 300;    // so that no stage is skipped by a lucky first 5 batches
  long stage_batches = 20000;      // a stage that has not converged by then ends training
  // engel: iterated-prediction stages k = 1..max_stage; `mix` = fraction of each batch made of
  // windows whose newest samples are the network's own predictions.
  int max_stage = est::kHorizon;
  double mix = 0.5;
  bool depth_up_to_k = true;       // stage k uses depths 1..k (false: exactly k, as the paper)
  Loss loss = Loss::mean;          // engel batches; rollout always averages
  // The paper's iterated prediction (paper_options() sets it with all it implies, max_stage up
  // to kPaperMaxStage): at the start of stage k >= 1 the current network rolls k steps on its
  // own outputs from every paper_cache_stride-th training and validation window, once; that
  // stage's batches mix these windows (their newest min(k, 150) samples predicted, target the
  // measured sample after them) with original one-step windows, `mix` of each batch cached.
  // The weights returned are those at the end of the last converged stage (no pick by metric).
  bool paper = false;
  int paper_cache_stride = 100;
  // rollout: unroll K steps on the network's own outputs, loss averaged over the K steps.
  int rollout_steps = est::kHorizon;
  long rollout_batches = 1000000;  // normally bounded by max_minutes
  double max_minutes = 30.0;       // wall budget for the whole run (resumes included)
  // Batch budget for the whole run (resumes included), 0 = none. Unlike max_minutes it does not
  // depend on how loaded the machine is, so a sweep's runs repeat bit for bit under any load.
  long max_batches = 0;
  std::string checkpoint_path;     // empty: no checkpoints
  double checkpoint_every_s = 60.0;
  std::string resume_path;         // empty: start fresh
  // On resume: continue from the checkpoint's best weights (not its last ones), and with
  // `learning_rate` rather than the rate stored with the Adam state (fine-tuning).
  bool resume_from_best = false;
  // Loss weight of the acceleration channels relative to velocity (the metric scores velocity;
  // predicted accelerations matter only as the network's own next inputs).
  double accel_weight = 1.0;
  int eval_windows = 512;          // fixed validation windows for the horizon-1..50 metric
  int eval_every_batches = 250;    // rollout: how often to run that metric
  bool progress = true;            // one updating progress line on stderr
  // Identifies the training data (sources, weights, split, hold-outs, scaler); recorded in
  // checkpoints, and a resume with a different one is refused.
  std::string data_setup;
};

// Mean over horizons 1..kHorizon and over vx,vy,vz of the squared error in (m/s)^2, from the
// network iterating on its own outputs, on a fixed set of windows.
struct HorizonMetric {
  double mlp_mse = 0.0;
  double const_vel_mse = 0.0;
  // The same per horizon h = 1..kHorizon (index h - 1), mean over windows and vx,vy,vz.
  std::vector<double> mlp_by_h, const_vel_by_h;
};

// How flat an MSE(h) curve is over its horizons: max / min, MSE(last) / MSE(first), and the
// exponent p of the least-squares fit MSE ~ h^p in log-log (0 = flat; constant velocity on
// smooth motion grows close to h^2).
struct Flatness {
  double max_over_min = 0.0;
  double last_over_first = 0.0;
  double loglog_slope = 0.0;
};
// Zeros when `mse_by_h` has fewer than 2 values or a value <= 0.
Flatness flatness(const std::vector<double>& mse_by_h);

struct LossPoint {
  long batch = 0;
  int stage = 0;
  double train_loss = 0.0;  // z units, this batch
  double val_loss = 0.0;    // z units, validation batch
};

// One engel stage of this run (a resumed run lists only the stages it trained itself).
struct StageRecord {
  int stage = 0;
  long batches = 0;
  double seconds = 0.0;  // cache build included
  bool converged = false;
  // paper: how often this stage's prediction cache was built (1 for every stage k >= 1),
  // its training windows and the forward passes rolled per window while building it (k).
  int cache_builds = 0;
  long cache_windows = 0;
  int predicted_steps = 0;
  double cache_seconds = 0.0;
  double val_mlp_mse = 0.0;  // horizon metric after the stage converged (0 if it did not)
};

struct TrainReport {
  int stages_converged = 0;    // engel: highest stage k that converged (0 = only one-step)
  bool one_step_converged = false;
  bool stopped_by_time = false;
  bool stopped_by_batches = false;  // max_batches reached (stopped_by_time is set too)
  // engel: the stage that did not converge within stage_batches and so ended training (-1:
  // none, i.e. time ran out or every stage up to max_stage converged: reached_max_stage).
  int failed_stage = -1;
  bool reached_max_stage = false;
  std::vector<StageRecord> stages;
  long batches = 0;
  double seconds = 0.0;        // wall time, summed over resumes
  HorizonMetric val{};         // of the returned (best) weights
  HorizonMetric train{};
  std::vector<LossPoint> history;  // every 100th batch, for plots
};

// `base` with the paper's procedure: paper, engel, random initial weights, no noise
// augmentation (noisy_fraction 0, input_noise_mm 0, no frozen carriers), summed squared error
// with equal channel weights, exactly k predicted steps, no minimum batches per stage (the
// threshold rule decides every stage) and max_stage = kPaperMaxStage. Everything else (lr,
// threshold, consecutive, stage_batches, mix, batch, seed, ...) is kept.
TrainOptions paper_options(TrainOptions base);

// Trains and returns the best weights (by validation horizon metric at stage/eval boundaries;
// paper: those at the end of the last converged stage), scaler included. On failure returns false
// and says why in `error` (no exceptions escape).
bool train_mlp(const TrainData& data, const TrainOptions& options, est::MlpWeights& out,
               TrainReport& report, std::string& error);

// The horizon metric for any weights (used by the trainer and by tests).
bool horizon_metric(const std::vector<Series>& trials, const est::MlpWeights& weights,
                    int windows, std::uint64_t seed, HorizonMetric& out, std::string& error);

// libtorch's forward pass of `weights` on one z-scored 900-input window (for tests that check
// the runtime MLP against it).
bool torch_forward(const est::MlpWeights& weights, const std::vector<float>& z_input,
                   std::vector<float>& z_output, std::string& error);

}  // namespace tandem::train
