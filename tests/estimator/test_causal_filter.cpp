#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "estimator/causal_filter.hpp"
#include "hal/sim/rng.hpp"

namespace tandem::est {
namespace {

constexpr double kDt = 0.005;
constexpr double kPi = 3.14159265358979323846;

TEST(CausalFilter, DocumentedDefaults) {
  const CausalFilter3 f;
  EXPECT_NEAR(f.velocity_delay_s(), 0.0305, 0.0005);
  EXPECT_NEAR(f.acceleration_delay_s(), 0.0704, 0.0005);
  EXPECT_NEAR(f.velocity_noise_gain(), 13.2, 0.1);
  EXPECT_NEAR(f.acceleration_noise_gain(), 248.0, 1.0);
  EXPECT_FALSE(f.ready());
}

TEST(CausalFilter, TableAtRestGivesZeroFromTheFirstSample) {
  CausalFilter3 f;
  for (int n = 0; n < 10; ++n) {
    f.push({1.5, -0.25, 0.75});
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(f.velocity_mps()[static_cast<std::size_t>(i)], 0.0, 1e-9);
      EXPECT_NEAR(f.acceleration_mps2()[static_cast<std::size_t>(i)], 0.0, 1e-6);
    }
  }
}

TEST(CausalFilter, RampGivesExactVelocity) {
  CausalFilter3 f;
  const std::array<double, 3> v0 = {0.6, -0.3, 0.05};
  for (int n = 0; n < 400; ++n) {
    const double t = n * kDt;
    f.push({1.0 + v0[0] * t, 2.0 + v0[1] * t, 0.7 + v0[2] * t});
  }
  ASSERT_TRUE(f.ready());
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(f.velocity_mps()[i], v0[i], 1e-7);
    EXPECT_NEAR(f.acceleration_mps2()[i], 0.0, 1e-5);
  }
}

TEST(CausalFilter, ParabolaGivesAccelerationAndVelocityWithTheDocumentedLag) {
  CausalFilter3 f;
  const double a0 = 0.8;
  double t = 0;
  for (int n = 0; n < 600; ++n) {
    t = n * kDt;
    // Start moving only once the filter is settled at rest, as a trial does.
    const double tm = std::max(0.0, t - 0.5);
    f.push({0.5 * a0 * tm * tm, 0.0, -0.25 * a0 * tm * tm});
  }
  const double tm = t - 0.5;
  EXPECT_NEAR(f.acceleration_mps2()[0], a0, 1e-5);
  EXPECT_NEAR(f.acceleration_mps2()[2], -0.5 * a0, 1e-5);
  EXPECT_NEAR(f.velocity_mps()[0], a0 * (tm - f.velocity_delay_s()), 1e-6);
  // The lag is real: without subtracting it the velocity would be off by a0 * 30 ms.
  EXPECT_GT(std::abs(f.velocity_mps()[0] - a0 * tm), 0.02);
}

TEST(CausalFilter, SinusoidRecoveredWithTheDocumentedDelay) {
  CausalFilter3 f;
  const double amp = 0.4, hz = 0.5, w = 2.0 * kPi * hz;
  double worst_v = 0, worst_a = 0;
  for (int n = 0; n < 2000; ++n) {
    const double t = n * kDt;
    f.push({amp * std::sin(w * t), 0.0, 0.0});
    if (n < 400) continue;  // transient of the first sample's cosine start
    const double tv = t - f.velocity_delay_s(), ta = t - f.acceleration_delay_s();
    worst_v = std::max(worst_v, std::abs(f.velocity_mps()[0] - amp * w * std::cos(w * tv)));
    worst_a = std::max(worst_a, std::abs(f.acceleration_mps2()[0] + amp * w * w * std::sin(w * ta)));
  }
  // Peak velocity 1.26 m/s, acceleration 3.9 m/s^2: within 0.5 % once the delay is accounted.
  EXPECT_LT(worst_v, 0.005 * amp * w);
  EXPECT_LT(worst_a, 0.005 * amp * w * w);
}

TEST(CausalFilter, WhiteNoiseGainMatchesTheReportedGain) {
  CausalFilter3 f;
  sim::Rng rng(12);
  const double sigma = 0.0003;
  double sv = 0, sa = 0;
  int n_used = 0;
  for (int n = 0; n < 100000; ++n) {
    f.push({sigma * rng.normal(), 0.0, 0.0});
    if (n < 200) continue;
    sv += f.velocity_mps()[0] * f.velocity_mps()[0];
    sa += f.acceleration_mps2()[0] * f.acceleration_mps2()[0];
    ++n_used;
  }
  EXPECT_NEAR(std::sqrt(sv / n_used), f.velocity_noise_gain() * sigma, 0.03 * f.velocity_noise_gain() * sigma);
  EXPECT_NEAR(std::sqrt(sa / n_used), f.acceleration_noise_gain() * sigma, 0.03 * f.acceleration_noise_gain() * sigma);
}

TEST(CausalFilter, ResetStartsOver) {
  CausalFilter3 a, b;
  for (int n = 0; n < 100; ++n) a.push({n * 0.01, 0.0, 0.0});
  a.reset();
  EXPECT_FALSE(a.ready());
  for (int n = 0; n < 100; ++n) {
    a.push({std::sin(n * 0.1), 1.0, 0.0});
    b.push({std::sin(n * 0.1), 1.0, 0.0});
  }
  EXPECT_EQ(a.velocity_mps(), b.velocity_mps());
  EXPECT_EQ(a.acceleration_mps2(), b.acceleration_mps2());
  const est::Sample s = a.sample();
  EXPECT_FLOAT_EQ(s[0], static_cast<float>(a.velocity_mps()[0]));
  EXPECT_FLOAT_EQ(s[3], static_cast<float>(a.acceleration_mps2()[0]));
}

TEST(CausalFilter, ValidateNamesTheField) {
  EXPECT_EQ(validate(CausalFilterConfig{}), nullptr);
  CausalFilterConfig c;
  c.position_cutoff_hz = 150.0;
  ASSERT_NE(validate(c), nullptr);
  EXPECT_NE(std::strstr(validate(c), "position_cutoff_hz"), nullptr);
  c = {};
  c.velocity_cutoff_hz = -1.0;
  EXPECT_NE(std::strstr(validate(c), "velocity_cutoff_hz"), nullptr);
  c = {};
  c.sample_period_s = 0.0;
  EXPECT_NE(std::strstr(validate(c), "sample_period_s"), nullptr);
}

}  // namespace
}  // namespace tandem::est
