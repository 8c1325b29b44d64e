// The preview feed-forward (control/preview.hpp) and preview mode of the controller.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "control/controller.hpp"
#include "control/preview.hpp"

namespace tandem::ctrl {
namespace {

// The plan solved densely (Gaussian elimination of the same normal equations), to check the
// O(n) sweep against. Fixed-size storage: n <= est::kHorizon.
constexpr std::size_t kN = est::kHorizon;
using Vec = std::array<double, kN>;

double dense_first(const Vec& v, std::size_t n, double start, double lambda) {
  std::array<std::array<double, kN + 1>, kN> a{};
  for (std::size_t k = 0; k < n; ++k) {
    // d/du_k of sum (u_j - v_j)^2 + lambda sum (u_j - u_{j-1})^2, halved
    a[k][k] += 1.0 + lambda;  // (u_k - v_k) and the (u_k - u_{k-1}) term
    if (k > 0) a[k][k - 1] -= lambda;
    if (k + 1 < n) {
      a[k][k] += lambda;  // the (u_{k+1} - u_k) term
      a[k][k + 1] -= lambda;
    }
    a[k][kN] = v[k] + (k == 0 ? lambda * start : 0.0);
  }
  for (std::size_t c = 0; c < n; ++c) {
    for (std::size_t r = c + 1; r < n; ++r) {
      const double f = a[r][c] / a[c][c];
      for (std::size_t j = c; j < n; ++j) a[r][j] -= f * a[c][j];
      a[r][kN] -= f * a[c][kN];
    }
  }
  Vec u{};
  for (std::size_t i = n; i-- > 0;) {
    double s = a[i][kN];
    for (std::size_t j = i + 1; j < n; ++j) s -= a[i][j] * u[j];
    u[i] = s / a[i][i];
  }
  return u[0];
}

est::Prediction rows(const Vec& vx, std::size_t n = kN) {
  est::Prediction p{};
  for (std::size_t k = 0; k < n; ++k) p[k][0] = static_cast<float>(vx[k]);
  return p;
}

est::Prediction constant(float vx) {
  est::Prediction p{};
  for (auto& row : p) row = est::Sample{vx, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
  return p;
}

StateEstimate still_estimate(float measured_vx) {
  StateEstimate e;
  e.arms_valid = e.odometry_valid = e.reference_set = e.filter_ready = e.valid = true;
  e.forces_valid = true;  // no force on the grippers: the tank pays from its start
  e.gripper_position_m[0] = {0.7, 0.2, 0.1};
  e.gripper_position_m[1] = {0.7, -0.2, 0.1};
  e.sample[0] = measured_vx;
  return e;
}

ControllerConfig preview_config(double lambda) {
  ControllerConfig c;
  c.mode = ControlMode::preview;
  c.preview_smoothing = lambda;
  c.ff_gain = 1.0;
  c.max_accel_mps2 = 100.0;  // the feed-forward itself is under test, not the rate limiter
  return c;
}

TEST(Preview, MatchesTheDenseSolutionOfItsNormalEquations) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> d(-1.0, 1.0);
  for (std::size_t n : {std::size_t{1}, std::size_t{2}, std::size_t{7}, kN}) {
    for (double lambda : {0.0, 1.0, 100.0, 1e4}) {
      // The rows are floats: the dense solve gets the rounded values.
      Vec v{};
      for (std::size_t k = 0; k < n; ++k) v[k] = static_cast<double>(static_cast<float>(d(rng)));
      const double start = d(rng);
      const double want = lambda == 0.0 ? v[0] : dense_first(v, n, start, lambda);
      EXPECT_NEAR(preview_first(rows(v, n), static_cast<int>(n), 0, start, lambda), want, 1e-9)
          << "n=" << n << " lambda=" << lambda;
    }
  }
}

TEST(Preview, FlatPredictionIsAFirstOrderLowPassWithTheAnalyticPole) {
  for (double lambda : {4.0, 25.0, 100.0}) {
    const est::Prediction p = constant(1.0f);
    const double u1 = preview_first(p, est::kHorizon, 0, 0.0, lambda);
    const double u2 = preview_first(p, est::kHorizon, 0, u1, lambda);
    // u_{t+1} - v = r (u_t - v) with v = 1: r from two consecutive ticks
    EXPECT_NEAR(1.0 - u1, preview_flat_pole(lambda), 1e-3) << lambda;
    EXPECT_NEAR((1.0 - u2) / (1.0 - u1), preview_flat_pole(lambda), 1e-3) << lambda;
  }
  EXPECT_EQ(preview_flat_pole(0.0), 0.0);
  // The plan's value at rest on a flat prediction is the prediction itself.
  EXPECT_NEAR(preview_first(constant(0.4f), est::kHorizon, 0, 0.4, 100.0), 0.4, 1e-7);
}

// The person is predicted to stop 20 steps (0.1 s) from now. intent's slice (steps 6-10) still
// says full speed, so it keeps pushing; the plan sees the stop and starts braking now.
TEST(Preview, BrakesBeforeAPredictedStopThatIntentDoesNotSee) {
  Vec stop{};
  for (std::size_t k = 0; k < 20; ++k) stop[k] = 0.6;
  const est::Prediction p = rows(stop);
  ControllerConfig ci = preview_config(100.0);
  ci.mode = ControlMode::intent;
  Controller intent(ci);
  Controller preview(preview_config(100.0));
  const StateEstimate e = still_estimate(0.6f);
  // Cruise first, so both feed forward 0.6 m/s.
  for (int k = 0; k < 400; ++k) {
    intent.step(e, constant(0.6f), est::kHorizon);
    preview.step(e, constant(0.6f), est::kHorizon);
  }
  ASSERT_NEAR(preview.output().feedforward.vx_mps, 0.6, 1e-4)
      << to_string(preview.output().fallback_reason) << " tank " << preview.output().tank.energy_j;
  const double before = preview.output().feedforward.vx_mps;
  EXPECT_NEAR(intent.step(e, p, est::kHorizon).feedforward.vx_mps, 0.6, 1e-6);
  const double braking = preview.step(e, p, est::kHorizon).feedforward.vx_mps;
  EXPECT_LT(braking, before - 0.005);
  EXPECT_GT(braking, 0.5);  // smoothly: not a jump to the final value
  // The same stop predicted 0.1 s ahead for 10 more ticks (0.05 s): intent still pushes at full
  // speed, the plan has already shed more than 5 % of it.
  for (int k = 0; k < 10; ++k) {
    intent.step(e, p, est::kHorizon);
    preview.step(e, p, est::kHorizon);
  }
  EXPECT_NEAR(intent.output().feedforward.vx_mps, 0.6, 1e-6);
  EXPECT_LT(preview.output().feedforward.vx_mps, 0.57);
}

TEST(Preview, NeedsAndChecksTheWholeHorizon) {
  const StateEstimate e = still_estimate(0.3f);
  est::Prediction far_nan = constant(0.3f);
  far_nan[40][1] = std::numeric_limits<float>::quiet_NaN();  // beyond intent's rows
  est::Prediction far_fast = constant(0.3f);
  far_fast[45][0] = 3.0f;
  struct Case {
    const est::Prediction& p;
    int steps;
    FallbackReason why;
  };
  const Case cases[] = {{far_nan, est::kHorizon, FallbackReason::non_finite},
                        {far_fast, est::kHorizon, FallbackReason::out_of_range},
                        {constant(0.3f), est::kHorizon - 1, FallbackReason::no_prediction}};
  for (const Case& c : cases) {
    Controller ctl(preview_config(100.0));
    const ControlOutput& out = ctl.step(e, c.p, c.steps);
    EXPECT_TRUE(out.fallback);
    EXPECT_EQ(out.fallback_reason, c.why) << to_string(out.fallback_reason);
    EXPECT_EQ(out.feedforward.vx_mps, 0.0);
  }
  // And intent, which reads rows 5-9 only, uses the far_nan prediction.
  ControllerConfig ci = preview_config(100.0);
  ci.mode = ControlMode::intent;
  Controller intent(ci);
  EXPECT_TRUE(intent.step(e, far_nan, est::kHorizon).feedforward_used);
}

// After a fallback the plan restarts from zero feed-forward and ramps in with the pole.
TEST(Preview, RampsInAfterAFallback) {
  Controller ctl(preview_config(100.0));
  const StateEstimate e = still_estimate(0.5f);
  for (int k = 0; k < 300; ++k) ctl.step(e, constant(0.5f), est::kHorizon);
  ASSERT_NEAR(ctl.output().feedforward.vx_mps, 0.5, 1e-4);
  EXPECT_TRUE(ctl.step(e, constant(0.5f), 0).fallback);
  const double first = ctl.step(e, constant(0.5f), est::kHorizon).feedforward.vx_mps;
  EXPECT_NEAR(first, 0.5 * (1.0 - preview_flat_pole(100.0)), 2e-3);
}

TEST(Preview, ConfigValidationNamesTheField) {
  ControllerConfig c = preview_config(-1.0);
  ASSERT_NE(validate(c), nullptr);
  EXPECT_NE(std::string(validate(c)).find("preview_smoothing"), std::string::npos);
  c.preview_smoothing = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(validate(c), nullptr);
  c.preview_smoothing = 0.0;
  EXPECT_EQ(validate(c), nullptr);
  EXPECT_STREQ(to_string(ControlMode::preview), "preview");
}

}  // namespace
}  // namespace tandem::ctrl
