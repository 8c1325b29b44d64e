#pragma once
// Dataset of dyad trials as the robot would see them: positions from trial CSVs (see
// tools/data/FORMAT.md) -> 200 Hz grid (repeated frames and short gaps repaired) -> the
// controller's own causal filter (control/causal_filter.hpp) -> 6-channel samples
// vx, vy, vz [m/s], ax, ay, az [m/s^2]. Offline code: allocates, and reports bad input by
// throwing DataError whose message names the file and line.
//
// Repair rules (what the robot-side filter would otherwise see as spikes):
// - a row whose x, y, z equal the previous row's exactly is a repeated (frozen) frame and is
//   treated as missing: real tracked markers never repeat to the micrometre;
// - the valid rows are resampled onto an exact 200 Hz grid from the first valid time, with
//   cubic Hermite interpolation (slopes from neighbouring rows), so small time jitter and other
//   capture rates work too;
// - a gap between valid rows longer than max_gap_s is not bridged: the trial is split there
//   into segments, each filtered from rest of its own; segments too short for one window plus
//   the horizon are dropped;
// - the first warmup_samples() of every segment (filter settling) are dropped;
// - trials flagged bad in the manifest are dropped.
#include <array>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "estimator/causal_filter.hpp"
#include "estimator/mlp_weights.hpp"
#include "estimator/types.hpp"

namespace tandem::data {

struct DataError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

using Vec3 = std::array<double, 3>;

struct TrialSamples {
  std::string file;      // as in the manifest (relative to the dataset directory)
  int dyad = 0;
  std::string task;
  int rep = 0;
  std::string follower;  // "sighted" / "blindfolded" (free text for foreign data)
  int segment = 0;       // > 0 only when a long gap split the trial
  bool test = false;     // a held-out test trial (manifest column split = test)
  std::vector<Vec3> positions_m;     // the 200 Hz grid after repair, world frame
  // The grid positions before positions_m that only warmed the filter up: a re-filtering
  // (noisy_samples) starts there, so its output has the same settled filter state.
  std::vector<Vec3> lead_in_m;
  std::vector<est::Sample> samples;  // same length: samples[k] is the filter output at k
  double t0_s = 0;                   // capture time of positions_m[0]
  // The velocity the predictions are also scored against (eval's "true" target), same length:
  // the exact velocity of the motion when the trial CSV carries it (synthetic trials,
  // velocity_true_exact), else zero_phase_velocity() of the grid positions (lead-in included).
  std::vector<Vec3> velocity_true_mps;
  bool velocity_true_exact = false;
};

struct Dataset {
  std::string dir;
  std::vector<TrialSamples> trials;
  int dropped_bad = 0;       // trials flagged bad in the manifest
  int dropped_short = 0;     // segments shorter than min_samples
  int held_out_test = 0;     // test trials not loaded (PreprocessOptions::include_test off)
  std::size_t repaired_frames = 0;  // grid samples that were interpolated over missing rows
  std::size_t total_samples() const;
};

struct PreprocessOptions {
  est::CausalFilterConfig filter{};
  double max_gap_s = 0.1;  // longest run of missing frames bridged by interpolation
  // Segments with fewer samples (after the warm-up) are dropped: one window + the eval horizon.
  int min_samples = est::kWindow + est::kMaxHorizon;
  // Test trials are for final numbers only: nothing that makes a choice (training, model or
  // parameter selection) loads them; only evaluation turns this on.
  bool include_test = false;
};

struct TrialCsv;

// A trial's valid rows (repeated frames dropped) cut at every gap longer than max_gap_s, each
// run resampled onto the exact dt_s grid from its first row: preprocessing steps 2-4 without
// the filter. Also what `tandem run --leader-trial` plays back (app/sim_backend.cpp).
struct GridSegment {
  double t0_s = 0;                // capture time of positions_m[0]
  std::vector<Vec3> positions_m;  // positions_m[k] at t0_s + k * dt_s
  std::size_t repaired = 0;       // grid samples interpolated over missing rows
  // The trial's true-velocity columns resampled the same way (empty when it has none): exact
  // on rows that lie on the grid, interpolated over missing rows like the positions.
  std::vector<Vec3> velocity_true_mps;
};
std::vector<GridSegment> grid_segments(const TrialCsv& raw, double dt_s, double max_gap_s);

// Positions -> samples through the causal filter (segment already on the grid).
std::vector<est::Sample> filter_positions(const std::vector<Vec3>& positions_m,
                                          const est::CausalFilterConfig& filter);

// A zero-phase (non-causal, offline) velocity estimate of positions on a dt_s grid, the "true"
// target of trials without an exact velocity (real recordings): the positions are run through
// the causal filter's Butterworth-2 low-pass at cutoff_hz forward and then backward (phases
// cancel; magnitude squared, -6 dB at cutoff_hz), then differenced centrally ((p[k+1] -
// p[k-1]) / 2 dt, itself zero phase). Both ends are extended by point reflection (2 p0 - p[i]),
// which continues a ramp exactly, so the filters start and end without a step. Same length.
std::vector<Vec3> zero_phase_velocity(const std::vector<Vec3>& positions_m, double cutoff_hz,
                                      double dt_s);

// The trial's samples as a robot with noisier sensors would see them: white noise of std
// noise_m per axis on the grid positions, lead-in included (deterministic in `seed`), then the
// same filter from the same start, lead-in dropped: aligned with `samples`, no extra start-up
// transient. The evaluator's noisy sets and the trainer's noise augmentation both use it.
std::vector<est::Sample> noisy_samples(const TrialSamples& trial, double noise_m,
                                       std::uint64_t seed,
                                       const est::CausalFilterConfig& filter = {});

// Reads DIR/manifest.csv and every trial it lists that is not flagged bad.
Dataset load_dataset(const std::string& dir, const PreprocessOptions& options = {});

struct Split {
  std::vector<int> train_dyads, val_dyads, test_dyads;  // sorted
  std::vector<std::size_t> train, val, test;            // indices into Dataset::trials
};
// Dyads of test trials form the test set whatever the seed (the manifest decides, not a seed).
// The other dyads (not trials) are shuffled by `seed`; round(train_fraction * dyads) go to
// train, at least one to each side when there are two or more dyads. Throws DataError when a
// dyad has both test and development trials (its trials would leak across the split).
Split split_by_dyad(const Dataset& dataset, std::uint64_t seed, double train_fraction = 0.75);
// The same with the `excluded` dyads taken out before the shuffle: their trials are in neither
// list (a held-out dyad for leave-one-out); with none excluded it is split_by_dyad.
Split split_by_dyad_excluding(const Dataset& dataset, std::uint64_t seed, double train_fraction,
                              const std::vector<int>& excluded);

// Per-channel mean and standard deviation over every sample of the given trials (the training
// dyads). A channel with (near) zero spread gets std = 1 so z-scores stay finite.
est::Scaler fit_scaler(const Dataset& dataset, const std::vector<std::size_t>& trials);

// A window: inputs samples[start .. start + kWindow - 1], targets the `horizon` samples after.
struct WindowRef {
  std::size_t trial = 0;  // index into Dataset::trials
  std::size_t start = 0;
};
std::vector<WindowRef> index_windows(const Dataset& dataset, const std::vector<std::size_t>& trials,
                                     int horizon, int stride = 1);

// Copies of the sample series of the given trials (what the trainer consumes).
std::vector<std::vector<est::Sample>> sample_series(const Dataset& dataset,
                                                    const std::vector<std::size_t>& trials);

}  // namespace tandem::data
