#include "tools/data/baseline_fit.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>

#include "estimator/baselines.hpp"
#include "hal/sim/rng.hpp"

namespace tandem::data {
namespace {

// Runs score(i) for i in 0..n-1 on up to `threads` threads; results by index, so the outcome
// does not depend on scheduling.
std::vector<double> score_grid(std::size_t n, int threads,
                               const std::function<double(std::size_t)>& score) {
  std::vector<double> mse(n, 0.0);
  std::atomic<std::size_t> next{0};
  std::mutex error_mutex;
  std::exception_ptr error;
  auto worker = [&] {
    try {
      for (std::size_t i = next++; i < n; i = next++) mse[i] = score(i);
    } catch (...) {
      const std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
      next = n;
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::clamp(threads, 1, 64); ++t) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
  return mse;
}

// First minimum: a tie goes to the earlier (simpler / lower-noise) grid point.
std::size_t argmin(const std::vector<double>& v) {
  std::size_t best = 0;
  for (std::size_t i = 1; i < v.size(); ++i)
    if (v[i] < v[best]) best = i;
  return best;
}

template <class Kalman>
KalmanFit fit_kalman(const std::vector<FitSeries>& series, const FitOptions& o,
                     const std::vector<double>& grid) {
  if (grid.empty()) throw DataError("baseline fit: empty q/r grid");
  if (count_fit_windows(series, o) == 0)
    throw DataError("baseline fit: no training window of one window + the fit horizon");
  const double r = measured_r_var_mps2(series);
  const std::vector<double> mse = score_grid(grid.size(), o.threads, [&](std::size_t i) {
    Kalman k(est::KalmanNoise{grid[i] * r, r});
    return score_predictor(k, series, o);
  });
  const std::size_t best = argmin(mse);
  return {est::KalmanNoise{grid[best] * r, r}, mse[best]};
}

}  // namespace

std::vector<double> FitOptions::log_grid(double from_exp10, double to_exp10) {
  std::vector<double> g;
  for (int i = 0; from_exp10 + 0.5 * i <= to_exp10 + 1e-9; ++i)
    g.push_back(std::pow(10.0, from_exp10 + 0.5 * i));
  return g;
}

std::vector<FitSeries> training_series(const Dataset& ds, const std::vector<std::size_t>& train,
                                       double noise_m, std::uint64_t noise_seed) {
  std::vector<FitSeries> out;
  out.reserve(train.size());
  for (std::size_t i : train) {
    if (i >= ds.trials.size()) throw DataError("baseline fit: trial index out of range");
    const TrialSamples& t = ds.trials[i];
    if (t.test)
      throw DataError("baseline fit: " + t.file +
                      " is a held-out test trial, expected training trials only");
    FitSeries s;
    // The same per-trial seed as the evaluator's noisy sets: the training rows see the same noise.
    s.inputs = noise_m > 0 ? noisy_samples(t, noise_m, sim::Rng::mix(noise_seed, i)) : t.samples;
    s.targets = t.samples;
    out.push_back(std::move(s));
  }
  return out;
}

double measured_r_var_mps2(const std::vector<FitSeries>& series) {
  double sum = 0;
  std::size_t n = 0;
  for (const FitSeries& s : series) {
    for (std::size_t k = 0; k < std::min(s.inputs.size(), s.targets.size()); ++k) {
      for (std::size_t c = 0; c < 3; ++c) {
        const double e = static_cast<double>(s.inputs[k][c]) - static_cast<double>(s.targets[k][c]);
        sum += e * e;
      }
      n += 3;
    }
  }
  return std::max(1e-12, n ? sum / static_cast<double>(n) : 0.0);
}

std::size_t count_fit_windows(const std::vector<FitSeries>& series, const FitOptions& o) {
  std::size_t n = 0;
  const std::size_t need =
      static_cast<std::size_t>(est::kWindow + std::clamp(o.horizon, 1, est::kMaxHorizon));
  for (const FitSeries& s : series) {
    const std::size_t len = std::min(s.inputs.size(), s.targets.size());
    if (len >= need) n += (len - need) / static_cast<std::size_t>(std::max(1, o.stride)) + 1;
  }
  return n;
}

double score_predictor(est::Predictor& p, const std::vector<FitSeries>& series,
                       const FitOptions& o) {
  const int horizon = std::clamp(o.horizon, 1, est::kMaxHorizon);
  const auto stride = static_cast<std::size_t>(std::max(1, o.stride));
  auto out = std::make_unique<est::Prediction>();
  double sum = 0;
  std::size_t windows = 0;
  for (const FitSeries& s : series) {
    p.reset();
    const std::size_t n = std::min(s.inputs.size(), s.targets.size());
    for (std::size_t k = 0; k < n; ++k) {
      p.push(s.inputs[k]);
      if (k + 1 < static_cast<std::size_t>(est::kWindow)) continue;
      const std::size_t start = k + 1 - est::kWindow;
      if (start % stride != 0 || k + static_cast<std::size_t>(horizon) >= n) continue;
      p.predict(horizon, *out);
      ++windows;
      for (std::size_t h = 0; h < static_cast<std::size_t>(horizon); ++h) {
        const est::Sample& t = s.targets[k + 1 + h];
        for (std::size_t c = 0; c < 3; ++c) {
          const double e = static_cast<double>((*out)[h][c]) - static_cast<double>(t[c]);
          sum += e * e;
        }
      }
    }
  }
  if (windows == 0)
    throw DataError("baseline fit: no training window of one window + the fit horizon");
  const double mse = sum / (3.0 * static_cast<double>(horizon) * static_cast<double>(windows));
  // A diverging candidate must lose, not poison the argmin with NaN.
  return std::isfinite(mse) ? mse : 1e300;
}

KalmanFit fit_kalman_cv(const std::vector<FitSeries>& series, const FitOptions& o) {
  return fit_kalman<est::KalmanCvPredictor>(series, o, o.cv_q_over_r);
}

KalmanFit fit_kalman_ca(const std::vector<FitSeries>& series, const FitOptions& o) {
  return fit_kalman<est::KalmanCaPredictor>(series, o, o.ca_q_over_r);
}

PolyFit fit_poly(const std::vector<FitSeries>& series, const FitOptions& o) {
  std::vector<std::pair<int, int>> grid;  // (degree, span), simpler (lower degree) first
  for (int d : o.poly_degrees)
    for (int s : o.poly_spans)
      if (d >= 0 && d <= est::PolyPredictor::kMaxDegree && s >= std::max(2, d + 1) &&
          s <= est::kWindow)
        grid.emplace_back(d, s);
  if (grid.empty()) throw DataError("baseline fit: empty polynomial grid");
  const std::vector<double> mse = score_grid(grid.size(), o.threads, [&](std::size_t i) {
    auto p = std::make_unique<est::PolyPredictor>(grid[i].first, grid[i].second);
    return score_predictor(*p, series, o);
  });
  const std::size_t best = argmin(mse);
  return {grid[best].first, grid[best].second, mse[best]};
}

BaselineFit fit_baselines(const std::vector<FitSeries>& series, const FitOptions& o) {
  BaselineFit f;
  f.windows = count_fit_windows(series, o);
  f.cv = fit_kalman_cv(series, o);
  f.ca = fit_kalman_ca(series, o);
  f.poly = fit_poly(series, o);
  return f;
}

}  // namespace tandem::data
