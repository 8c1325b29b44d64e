#include "tools/data/motion_stats.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace tandem::data {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRate = 200.0;

MotionSeries make(std::size_t n, Vec3 (*vel)(double)) {
  MotionSeries m;
  for (std::size_t k = 0; k < n; ++k) {
    m.velocity_mps.push_back(vel(static_cast<double>(k) / kRate));
    m.accel_mps2.push_back({0.0, 0.0, 0.0});
  }
  return m;
}

TEST(MotionStats, ConstantVelocityHasZeroCvErrorAndAllPowerAtDc) {
  const MotionStats s = motion_stats({make(3000, [](double) { return Vec3{0.6, -0.8, 0.0}; })});
  for (double e : s.cv_mse) EXPECT_NEAR(e, 0.0, 1e-20);
  EXPECT_NEAR(s.horizontal.mean, 1.0, 1e-12);
  EXPECT_NEAR(s.horizontal.p10, 1.0, 1e-12);
  EXPECT_NEAR(s.horizontal.rest_fraction, 0.0, 1e-12);
  EXPECT_NEAR(s.vertical.rest_fraction, 1.0, 1e-12);
  EXPECT_GT(s.horizontal_bands.fraction[0], 0.999);
  // Parseval: the PSD integrates to the mean square.
  EXPECT_NEAR(s.horizontal_bands.total, 1.0, 0.01);
}

TEST(MotionStats, SinusoidSpectrumPeaksAtItsFrequency) {
  // 3 Hz in x, amplitude 0.5 m/s: mean square 0.125, all in the 2-4 Hz band.
  const MotionStats s =
      motion_stats({make(8000, [](double t) { return Vec3{0.5 * std::sin(2.0 * kPi * 3.0 * t), 0.0, 0.0}; })});
  std::size_t peak = 0;
  for (std::size_t k = 0; k < s.psd[0].size(); ++k)
    if (s.psd[0][k] > s.psd[0][peak]) peak = k;
  EXPECT_NEAR(s.freq_hz[peak], 3.0, 0.2);
  EXPECT_GT(s.horizontal_bands.fraction[3], 0.99);
  EXPECT_NEAR(s.horizontal_bands.centroid_hz, 3.0, 0.1);
  EXPECT_NEAR(s.horizontal_bands.total, 0.125, 0.005);
  // Constant velocity over h steps of a sinusoid: E[(v(t+h) - v(t))^2] = A^2 (1 - cos(w h dt)),
  // averaged over 3 channels; normalized, exactly 1 - autocorrelation = 1 - cos(w h dt).
  for (int h : {1, 10, 33, 100}) {
    const double c = std::cos(2.0 * kPi * 3.0 * h / kRate);
    EXPECT_NEAR(s.cv_mse[static_cast<std::size_t>(h - 1)], 0.25 * (1.0 - c) / 3.0, 2e-3 * 0.25) << h;
    EXPECT_NEAR(s.cv_normalized[static_cast<std::size_t>(h - 1)], 1.0 - c, 0.01) << h;
  }
}

TEST(MotionStats, KnownSpeedDistribution) {
  // Horizontal speed ramps uniformly 0 -> 1 m/s; vertical speed is |0.2 sin|.
  const MotionStats s = motion_stats({make(10001, [](double t) {
    return Vec3{0.0, t / 50.0, 0.2 * std::sin(2.0 * kPi * t)};
  })});
  EXPECT_NEAR(s.horizontal.mean, 0.5, 1e-3);
  EXPECT_NEAR(s.horizontal.p10, 0.1, 1e-3);
  EXPECT_NEAR(s.horizontal.p50, 0.5, 1e-3);
  EXPECT_NEAR(s.horizontal.p90, 0.9, 1e-3);
  EXPECT_NEAR(s.horizontal.p99, 0.99, 1e-3);
  EXPECT_NEAR(s.horizontal.rest_fraction, 0.05, 1e-3);
  EXPECT_NEAR(s.vertical.mean, 0.2 * 2.0 / kPi, 1e-3);  // mean of |sin| = 2/pi
  // |sin| < 0.25 for a share (2/pi) asin(0.25) of the time.
  // (200 samples a period: each of the four zero crossings counts 8 or 9 samples.)
  EXPECT_NEAR(s.vertical.rest_fraction, 2.0 / kPi * std::asin(0.25), 0.012);
}

TEST(MotionStats, ShortSeriesWeighInByLengthAndEmptyInputIsAnError) {
  // Two short bursts of the same sinusoid (each below one Welch segment): same spectrum as one.
  auto f = [](double t) { return Vec3{0.0, 0.0, 0.3 * std::sin(2.0 * kPi * 5.0 * t)}; };
  const MotionStats one = motion_stats({make(800, f)});
  const MotionStats two = motion_stats({make(800, f), make(800, f)});
  EXPECT_NEAR(one.vertical_bands.total, two.vertical_bands.total, 1e-9);
  EXPECT_GT(one.vertical_bands.fraction[4], 0.9);  // 4-8 Hz
  EXPECT_EQ(two.series, 2u);
  EXPECT_EQ(two.samples, 1600u);
  EXPECT_THROW(motion_stats({}), DataError);
}

}  // namespace
}  // namespace tandem::data
