#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "hal/sim/rng.hpp"
#include "tools/data/baseline_fit.hpp"

namespace tandem::data {
namespace {

constexpr double kDt = est::kSamplePeriodS;

// Motion exactly of a Kalman model's kind: per axis a velocity random walk (CV, white
// acceleration of density q) or an integrated random walk (CA, white jerk, discretised exactly
// with the covariance the filter assumes), measured with white noise of variance r; the
// targets are the true velocities.
std::vector<FitSeries> synthetic(bool ca, double q, double r, int series, int samples,
                                 std::uint64_t seed) {
  sim::Rng rng(seed);
  std::vector<FitSeries> out(static_cast<std::size_t>(series));
  // Cholesky factor of q [dt^3/3, dt^2/2; dt^2/2, dt].
  const double l11 = std::sqrt(q * kDt * kDt * kDt / 3.0);
  const double l21 = q * kDt * kDt / 2.0 / l11;
  const double l22 = std::sqrt(q * kDt - l21 * l21);
  for (FitSeries& s : out) {
    double v[3] = {}, a[3] = {};
    for (int k = 0; k < samples; ++k) {
      est::Sample in{}, truth{};
      for (std::size_t c = 0; c < 3; ++c) {
        if (ca) {
          const double n1 = rng.normal(), n2 = rng.normal();
          v[c] += kDt * a[c] + l11 * n1;
          a[c] += l21 * n1 + l22 * n2;
        } else {
          v[c] += std::sqrt(q * kDt) * rng.normal();
        }
        truth[c] = static_cast<float>(v[c]);
        in[c] = static_cast<float>(v[c] + std::sqrt(r) * rng.normal());
      }
      s.inputs.push_back(in);
      s.targets.push_back(truth);
    }
  }
  return out;
}

double grid_steps(double chosen, double truth) {
  return std::abs(std::log10(chosen / truth)) / 0.5;
}

TEST(BaselineFit, KalmanCvFindsTheTrueNoiseRatio) {
  const double q = 1.0, r = 1e-4;  // q / r = 1e4 1/s, a grid point
  const auto data = synthetic(false, q, r, 8, 2000, 1);
  FitOptions o;
  o.stride = 10;
  EXPECT_NEAR(measured_r_var_mps2(data), r, 0.05 * r);
  const KalmanFit f = fit_kalman_cv(data, o);
  std::printf("  kalman_cv: chosen q/r %.3g (true %.3g), r %.3g (true %.3g)\n",
              f.noise.q_psd / f.noise.r_var_mps2, q / r, f.noise.r_var_mps2, r);
  EXPECT_LE(grid_steps(f.noise.q_psd / f.noise.r_var_mps2, q / r), 1.0 + 1e-9);
}

TEST(BaselineFit, KalmanCaFindsTheTrueNoiseRatio) {
  const double q = 100.0, r = 1e-6;  // q / r = 1e8 1/s^3
  const auto data = synthetic(true, q, r, 8, 2000, 2);
  FitOptions o;
  o.stride = 10;
  const KalmanFit f = fit_kalman_ca(data, o);
  std::printf("  kalman_ca: chosen q/r %.3g (true %.3g)\n", f.noise.q_psd / f.noise.r_var_mps2,
              q / r);
  EXPECT_LE(grid_steps(f.noise.q_psd / f.noise.r_var_mps2, q / r), 1.0 + 1e-9);
}

// Noise-free quadratic velocity: any degree >= 2 is exact, a lower one is not.
TEST(BaselineFit, PolyPicksADegreeThatModelsTheMotion) {
  std::vector<FitSeries> data(3);
  for (std::size_t i = 0; i < data.size(); ++i) {
    for (int k = 0; k < 600; ++k) {
      const double t = k * kDt;
      est::Sample s{};
      for (std::size_t c = 0; c < 3; ++c)
        s[c] = static_cast<float>(0.1 * static_cast<double>(c + i) + 0.3 * t - 0.2 * t * t);
      data[i].inputs.push_back(s);
      data[i].targets.push_back(s);
    }
  }
  FitOptions o;
  o.stride = 25;
  const PolyFit f = fit_poly(data, o);
  EXPECT_GE(f.degree, 2);
  EXPECT_LT(f.mse, 1e-9);
}

TEST(BaselineFit, DeterministicAcrossThreadCounts) {
  const auto data = synthetic(true, 10.0, 1e-5, 2, 800, 3);
  FitOptions o;
  o.stride = 30;
  o.threads = 1;
  const BaselineFit a = fit_baselines(data, o);
  o.threads = 2;
  const BaselineFit b = fit_baselines(data, o);
  EXPECT_EQ(a.cv.noise.q_psd, b.cv.noise.q_psd);
  EXPECT_EQ(a.ca.mse, b.ca.mse);
  EXPECT_EQ(a.poly.mse, b.poly.mse);
  EXPECT_EQ(a.windows, count_fit_windows(data, o));
}

TEST(BaselineFit, RefusesTestTrialsAndTooShortData) {
  Dataset ds;
  TrialSamples t;
  t.file = "held_out.csv";
  t.test = true;
  t.samples.assign(400, est::Sample{});
  ds.trials.push_back(t);
  EXPECT_THROW(training_series(ds, {0}, 0.0, 1), DataError);
  ds.trials[0].test = false;
  EXPECT_EQ(training_series(ds, {0}, 0.0, 1).size(), 1u);
  const std::vector<FitSeries> short_data(
      1, FitSeries{std::vector<est::Sample>(100), std::vector<est::Sample>(100)});
  EXPECT_THROW(fit_kalman_cv(short_data, FitOptions{}), DataError);
}

}  // namespace
}  // namespace tandem::data
