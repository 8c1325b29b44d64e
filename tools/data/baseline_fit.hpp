#pragma once
// The free parameters of the engineer's baselines, chosen on training dyads only: the Kalman
// filters' process and measurement noise (estimator/kalman.hpp) and the polynomial
// extrapolation's degree and fit span (est::PolyPredictor). Criterion: the mean velocity MSE
// over horizons 1..fit horizon (50 = the controller's) on every stride-th window of the
// training series, targets the clean samples, as `tandem-lab eval` scores.
//
// Test dyads cannot reach a fit: training_series() is the only way from a Dataset to FitSeries
// and throws on a test trial, and evaluate() passes it the split's training list only.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "estimator/kalman.hpp"
#include "estimator/types.hpp"
#include "tools/data/dataset.hpp"

namespace tandem::data {

// What a predictor sees (inputs) and what it is scored against (targets), sample-aligned.
struct FitSeries {
  std::vector<est::Sample> inputs, targets;
};

// The training trials' series: clean inputs (noise_m = 0) or the evaluator's noisy inputs
// (same noise model and per-trial seeds as its *_noise sets). Throws DataError on a test trial.
std::vector<FitSeries> training_series(const Dataset& dataset,
                                       const std::vector<std::size_t>& train_trials, double noise_m,
                                       std::uint64_t noise_seed);

struct BaselineParams {
  est::KalmanNoise cv{1.0, 1e-6};
  est::KalmanNoise ca{100.0, 1e-6};
  int poly_degree = 2;
  int poly_span_samples = 40;
};

struct FitOptions {
  int stride = 20;  // every 100 ms: windows overlap heavily anyway
  int horizon = est::kHorizon;
  int threads = 2;
  // q / r grids (log-spaced, half decades), in 1/s for CV and 1/s^3 for CA. Only the ratio
  // changes a Kalman prediction (estimator/kalman.hpp), so r is not searched: it is measured.
  std::vector<double> cv_q_over_r = log_grid(-3.0, 7.0);
  std::vector<double> ca_q_over_r = log_grid(-3.0, 11.0);
  std::vector<int> poly_degrees = {0, 1, 2, 3, 4, 6, 8};
  std::vector<int> poly_spans = {5, 10, 20, 40, 75, 150};
  // 10^from, 10^(from + 0.5), ..., 10^to.
  static std::vector<double> log_grid(double from_exp10, double to_exp10);
};

struct KalmanFit {
  est::KalmanNoise noise;
  double mse = 0;  // at the chosen point, (m/s)^2
};
struct PolyFit {
  int degree = 0, span_samples = 0;
  double mse = 0;
};
struct BaselineFit {
  KalmanFit cv, ca;
  PolyFit poly;
  std::size_t windows = 0;  // scored per grid point
  BaselineParams params() const { return {cv.noise, ca.noise, poly.degree, poly.span_samples}; }
};

// r from the data: the mean squared difference of input and target velocity (the measurement
// noise as the predictors actually see it), floored at 1e-12 (m/s)^2 for clean inputs.
double measured_r_var_mps2(const std::vector<FitSeries>& series);
// Windows that score_predictor() scores with these options.
std::size_t count_fit_windows(const std::vector<FitSeries>& series, const FitOptions& options);
// Mean velocity MSE over horizons 1..options.horizon on every options.stride-th full window.
double score_predictor(est::Predictor& p, const std::vector<FitSeries>& series,
                       const FitOptions& options);

KalmanFit fit_kalman_cv(const std::vector<FitSeries>& series, const FitOptions& options);
KalmanFit fit_kalman_ca(const std::vector<FitSeries>& series, const FitOptions& options);
PolyFit fit_poly(const std::vector<FitSeries>& series, const FitOptions& options);
BaselineFit fit_baselines(const std::vector<FitSeries>& series, const FitOptions& options);

}  // namespace tandem::data
