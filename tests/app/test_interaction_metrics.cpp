// The pHRI measures of a run (app/interaction_metrics.hpp) on synthetic signals whose answers
// are known exactly.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "app/interaction_metrics.hpp"

using tandem::app::InteractionMetrics;
using tandem::app::InteractionTruth;

namespace {

constexpr double kDt = 0.005;
constexpr double kTwoPi = 6.28318530717958647692;

// A truth sample with the table far from the goal, so only what a test sets matters.
InteractionTruth away(double t_s) {
  InteractionTruth s;
  s.elapsed_s = t_s;
  s.goal_error_m = 1.0;
  s.goal_yaw_error_rad = 1.0;
  return s;
}

// A planar velocity whose x and y differ in phase and whose period (4 s) is longer than the
// whole lag range, so exactly one lag within +-1 s lines the two signals up.
void leader_velocity(double t_s, double& vx, double& vy) {
  vx = 0.4 * std::sin(kTwoPi * t_s / 4.0);
  vy = 0.2 * std::cos(kTwoPi * t_s / 4.0 + 0.3);
}

InteractionMetrics::Lag lag_of_delay(int delay_ticks) {
  InteractionMetrics m(kDt);
  for (int i = 0; i < 2000; ++i) {
    const double t = i * kDt;
    InteractionTruth s = away(t);
    leader_velocity(t, s.intent_vx_mps, s.intent_vy_mps);
    leader_velocity(t - delay_ticks * kDt, s.robot_vx_mps, s.robot_vy_mps);
    m.add_truth(s);
  }
  const auto lag = m.lag();
  EXPECT_TRUE(lag.has_value());
  return lag.value_or(InteractionMetrics::Lag{});
}

}  // namespace

TEST(InteractionMetrics, LagOfADelayedSineIsTheDelay) {
  for (int n : {0, 1, 37, 200, -1, -23, -200}) {
    const InteractionMetrics::Lag lag = lag_of_delay(n);
    EXPECT_NEAR(lag.lag_s, n * kDt, 1e-12) << "delay " << n << " ticks";
    EXPECT_NEAR(lag.correlation, 1.0, 1e-9) << "delay " << n << " ticks";
  }
}

// The same signal with its sign flipped never lines up: the peak is well below 1.
TEST(InteractionMetrics, LagCorrelationOfAnOpposedMotionIsLow) {
  InteractionMetrics m(kDt);
  for (int i = 0; i < 400; ++i) {
    InteractionTruth s = away(i * kDt);
    s.intent_vx_mps = std::sin(kTwoPi * i * kDt / 4.0);
    s.robot_vx_mps = -s.intent_vx_mps;
    m.add_truth(s);
  }
  ASSERT_TRUE(m.lag().has_value());
  EXPECT_LT(m.lag()->correlation, 0.5);
}

TEST(InteractionMetrics, WorkOfAConstantPower) {
  InteractionMetrics m(kDt);
  for (int i = 0; i < 400; ++i) {
    InteractionTruth s = away(i * kDt);
    s.human_power_w = 12.5;
    m.add_truth(s);
  }
  EXPECT_NEAR(m.human_work_j().value_or(0), 12.5 * 400 * kDt, 1e-9);
  EXPECT_NEAR(m.human_positive_work_j().value_or(0), 12.5 * 400 * kDt, 1e-9);
}

TEST(InteractionMetrics, HumanVerticalForceIsTheMeanOverTheSamples) {
  InteractionMetrics m(kDt);
  EXPECT_FALSE(m.human_vertical_force_mean_n().has_value());
  for (int i = 0; i < 400; ++i) {
    InteractionTruth s = away(i * kDt);
    s.human_force_z_n = i < 100 ? 80.0 : 40.0;
    m.add_truth(s);
  }
  EXPECT_NEAR(m.human_vertical_force_mean_n().value_or(0), (100 * 80.0 + 300 * 40.0) / 400, 1e-9);
}

// +3 W and -1 W on alternate ticks: the human puts in 3 W half the time and takes back 1 W the
// other half.
TEST(InteractionMetrics, PositiveWorkOfAnAlternatingPower) {
  InteractionMetrics m(kDt);
  for (int i = 0; i < 1000; ++i) {
    InteractionTruth s = away(i * kDt);
    s.human_power_w = i % 2 == 0 ? 3.0 : -1.0;
    m.add_truth(s);
  }
  EXPECT_NEAR(m.human_work_j().value_or(0), (3.0 - 1.0) * 500 * kDt, 1e-9);
  EXPECT_NEAR(m.human_positive_work_j().value_or(0), 3.0 * 500 * kDt, 1e-9);
}

// Position (c t^3, d t^3): velocity (3c t^2, 3d t^2), jerk (6c, 6d) everywhere. Second
// differences of a quadratic are exact, so is the RMS; a break in the middle restarts the
// differences without changing it.
TEST(InteractionMetrics, JerkOfACubic) {
  const double c = 0.8, d = -0.3;
  InteractionMetrics m(kDt);
  for (int i = 0; i < 600; ++i) {
    if (i == 300) m.break_chain();
    const double t = i * kDt;
    InteractionTruth s = away(t);
    s.base_vx_mps = 3.0 * c * t * t;
    s.base_vy_mps = 3.0 * d * t * t;
    m.add_truth(s);
  }
  EXPECT_NEAR(m.base_jerk_rms_mps3().value_or(0), 6.0 * std::hypot(c, d), 1e-6);
}

// A jump in velocity across a break (the robot stopped, then ran again) is no jerk.
TEST(InteractionMetrics, NoJerkAcrossABreak) {
  InteractionMetrics m(kDt);
  for (int i = 0; i < 20; ++i) {
    if (i == 10) m.break_chain();
    InteractionTruth s = away(i * kDt);
    s.base_vx_mps = i < 10 ? 0.0 : 0.5;
    m.add_truth(s);
  }
  EXPECT_DOUBLE_EQ(m.base_jerk_rms_mps3().value_or(-1), 0.0);
}

// Inside the tolerances from 2 s to 3 s, out again (the table overshoots), back in from 4 s to
// the end: complete at 4 s. A yaw error alone also counts as outside.
TEST(InteractionMetrics, TimeToCompleteIsTheLastEntryIntoTheGoal) {
  InteractionMetrics m(kDt);
  for (int i = 0; i <= 1200; ++i) {
    const double t = i * kDt;
    InteractionTruth s = away(t);
    const bool near = (i >= 400 && i < 600) || i >= 800;
    s.goal_error_m = near ? 0.04 : 0.2;
    s.goal_yaw_error_rad = i == 1000 ? 0.06 : 0.01;
    m.add_truth(s);
    if (i == 999) {
      ASSERT_TRUE(m.time_to_complete_s().has_value());
      EXPECT_NEAR(*m.time_to_complete_s(), 4.0, 1e-9);
    }
  }
  ASSERT_TRUE(m.time_to_complete_s().has_value());
  EXPECT_NEAR(*m.time_to_complete_s(), 1001 * kDt, 1e-9);  // the yaw slip at 5 s reset it
}

TEST(InteractionMetrics, TimeToCompleteIsUnsetWhenTheRunEndsOutside) {
  InteractionMetrics m(kDt);
  for (int i = 0; i < 100; ++i) {
    InteractionTruth s = away(i * kDt);
    s.goal_error_m = i < 90 ? 0.01 : 0.06;
    s.goal_yaw_error_rad = 0.0;
    m.add_truth(s);
  }
  EXPECT_FALSE(m.time_to_complete_s().has_value());
}

// A table already at the goal before the path starts (t < 0) took no time.
TEST(InteractionMetrics, TimeToCompleteCountsFromThePathsStart) {
  InteractionMetrics m(kDt);
  for (int i = 0; i < 100; ++i) {
    InteractionTruth s = away(-0.25 + i * kDt);
    s.goal_error_m = 0.0;
    s.goal_yaw_error_rad = 0.0;
    m.add_truth(s);
  }
  EXPECT_DOUBLE_EQ(m.time_to_complete_s().value_or(-1), 0.0);
}

// The real robot: forces only. The ground-truth measures stay unset (null in the JSON).
TEST(InteractionMetrics, WithoutGroundTruthOnlyThePeakForce) {
  InteractionMetrics m(kDt);
  for (double f : {3.0, 17.5, std::numeric_limits<double>::quiet_NaN(), 9.0}) m.add_force(f);
  EXPECT_DOUBLE_EQ(m.peak_force_n(), 17.5);
  EXPECT_FALSE(m.human_work_j().has_value());
  EXPECT_FALSE(m.human_positive_work_j().has_value());
  EXPECT_FALSE(m.lag().has_value());
  EXPECT_FALSE(m.base_jerk_rms_mps3().has_value());
  EXPECT_FALSE(m.time_to_complete_s().has_value());
}

// One non-finite sample is dropped: it neither poisons the sums nor pairs across itself.
TEST(InteractionMetrics, ANonFiniteSampleIsDropped) {
  InteractionMetrics m(kDt);
  for (int i = 0; i < 100; ++i) {
    InteractionTruth s = away(i * kDt);
    s.human_power_w = 1.0;
    s.intent_vx_mps = s.robot_vx_mps = 0.3;
    s.base_vx_mps = 0.1;
    if (i == 50) s.robot_vx_mps = std::numeric_limits<double>::quiet_NaN();
    m.add_truth(s);
  }
  EXPECT_NEAR(m.human_work_j().value_or(0), 99 * kDt, 1e-12);
  ASSERT_TRUE(m.lag().has_value());
  EXPECT_NEAR(m.lag()->correlation, 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(m.base_jerk_rms_mps3().value_or(-1), 0.0);
}
