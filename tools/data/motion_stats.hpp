#pragma once
// Statistics of a dataset's motion that a velocity predictor is sensitive to, so that the
// synthetic motion model can be compared with (and calibrated on) real recordings: speed
// distribution, velocity power spectrum (Welch), acceleration RMS and how the constant-velocity
// error grows with the horizon. Computed on the same preprocessed samples eval sees
// (load_dataset: 200 Hz grid, causal filter) and on a zero-phase velocity of the grid positions
// (central differences: no filter lag, so its cv error is the motion's own predictability).
#include <array>
#include <string>
#include <vector>

#include "estimator/types.hpp"
#include "tools/data/dataset.hpp"

namespace tandem::data {

// Velocity power bands [Hz]; the last one reaches the Nyquist frequency of the 200 Hz grid.
inline constexpr int kBands = 7;
inline constexpr std::array<double, kBands + 1> kBandEdgesHz = {0.0, 0.5, 1.0, 2.0, 4.0, 8.0, 20.0, 100.0};
inline constexpr double kRestSpeedMps = 0.05;
inline constexpr int kWelchSegment = 1024;  // 5.12 s at 200 Hz: 0.195 Hz resolution

// One continuous 200 Hz series of velocity and acceleration (m/s, m/s^2), world frame, z up.
struct MotionSeries {
  std::vector<Vec3> velocity_mps;
  std::vector<Vec3> accel_mps2;
};

struct SpeedStats {
  double mean = 0, p10 = 0, p50 = 0, p90 = 0, p99 = 0, max = 0;
  double rest_fraction = 0;  // share of samples below kRestSpeedMps
};

struct BandShares {
  std::array<double, kBands> fraction{};  // of the total power up to Nyquist
  double centroid_hz = 0;                 // power-weighted mean frequency
  double total = 0;                       // integral of the PSD, (m/s)^2 (= mean square)
};

struct MotionStats {
  std::size_t samples = 0;
  std::size_t series = 0;
  double duration_s = 0;
  SpeedStats horizontal, vertical;  // |(vx, vy)| and |vz|
  double accel_rms_horizontal_mps2 = 0, accel_rms_vertical_mps2 = 0;
  // One-sided Welch PSD, (m/s)^2/Hz, Hann window of kWelchSegment samples, 50 % overlap, no
  // detrending (velocity is zero-referenced: rest is zero, and the walk itself is the low band).
  // A series shorter than one segment contributes one Hann window of its own length, zero-padded.
  std::vector<double> freq_hz;
  std::array<std::vector<double>, 3> psd;  // per axis x, y, z
  BandShares horizontal_bands, vertical_bands;
  // Constant velocity held over h = 1..100 steps: mean over the windows and the three velocity
  // channels of (v[k+h] - v[k])^2, as tandem-lab eval's const_vel scores it with clean targets.
  std::array<double, est::kMaxHorizon> cv_mse{};
  // cv_mse / (2 * velocity variance), variance per channel about its mean, pooled: for a
  // stationary signal this is 1 - autocorrelation(h), comparable across speed levels.
  std::array<double, est::kMaxHorizon> cv_normalized{};
  double velocity_variance = 0;  // mean over the three channels, (m/s)^2
};

// Throws DataError when there are no samples at all.
MotionStats motion_stats(const std::vector<MotionSeries>& series, double rate_hz = 200.0);

// What the predictors see: the causal filter's velocity and acceleration of every segment.
std::vector<MotionSeries> filtered_series(const Dataset& ds, const std::vector<std::size_t>& trials);
// Central differences of the grid positions (lead-in included, ends dropped): no lag.
std::vector<MotionSeries> zero_phase_series(const Dataset& ds, const std::vector<std::size_t>& trials,
                                            double rate_hz = 200.0);

// {"samples":..,"speed_horizontal":{..},..,"cv_mse":[100],"cv_normalized":[100]}.
std::string motion_stats_json(const MotionStats& s);

}  // namespace tandem::data
