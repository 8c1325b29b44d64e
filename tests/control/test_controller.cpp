#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "control/controller.hpp"
#include "model/mecanum.hpp"

namespace tandem::ctrl {
namespace {

constexpr double kPi = 3.14159265358979323846;
const float kNaNf = std::numeric_limits<float>::quiet_NaN();

ControllerConfig config(ControlMode mode = ControlMode::follow) {
  ControllerConfig c;
  c.mode = mode;
  c.gain_xy_per_s = 2.0;
  c.gain_yaw_per_s = 2.0;
  c.max_speed_mps = 0.8;
  c.max_accel_mps2 = 1.0;
  c.deadband_m = 0.002;
  c.ff_horizon_steps = 10;
  c.ff_window_steps = 5;
  return c;
}

// Start pose of the handle (mid-point of the grippers) in the base frame, grippers 0.4 m apart.
constexpr double kP0x = 0.7;
constexpr double kP0y = 0.0;
constexpr double kHalfGrip = 0.2;

// A consistent estimate: the handle moved by (dx, dy) and the gripper line turned by dyaw.
StateEstimate estimate_with(double dx, double dy, double dyaw = 0.0) {
  StateEstimate e;
  e.arms_valid = e.odometry_valid = e.reference_set = e.filter_ready = e.valid = true;
  e.forces_valid =
      true;  // no force on the grippers: the energy tank pays the intent term from its start
  e.mean_displacement_m = {dx, dy, 0.0};
  e.yaw_displacement_rad = dyaw;
  const double px = kP0x + dx;
  const double py = kP0y + dy;
  // left gripper at +y: the left -> right line points along -y, turned by dyaw
  const double ox = -std::sin(dyaw) * kHalfGrip;
  const double oy = std::cos(dyaw) * kHalfGrip;
  e.gripper_position_m[0] = {px + ox, py + oy, 0.1};
  e.gripper_position_m[1] = {px - ox, py - oy, 0.1};
  e.reference_q_rad[0] = {0.1, -0.2, 0.3, 1.0, 0.0, 0.5, 0.0};
  e.reference_q_rad[1] = {-0.1, -0.2, -0.3, 1.0, 0.0, 0.5, 0.0};
  return e;
}

est::Prediction constant_prediction(float vx, float vy) {
  est::Prediction p{};
  for (auto& row : p) row = est::Sample{vx, vy, 0.0f, 0.0f, 0.0f, 0.0f};
  return p;
}

const est::Prediction kNoPrediction{};

TEST(Controller, ConfigValidationNamesTheField) {
  ControllerConfig c = config();
  EXPECT_EQ(validate(c), nullptr);
  c.ff_window_steps = 11;
  EXPECT_NE(std::string(validate(c)).find("ff_window_steps"), std::string::npos);
  c = config();
  c.ff_horizon_steps = 51;
  EXPECT_NE(std::string(validate(c)).find("ff_horizon_steps"), std::string::npos);
  c = config();
  c.max_accel_mps2 = std::nan("");
  EXPECT_NE(std::string(validate(c)).find("max_accel_mps2"), std::string::npos);
  c = config();
  c.stiffness_nm_per_rad[3] = -1.0;
  EXPECT_NE(std::string(validate(c)).find("stiffness_nm_per_rad"), std::string::npos);
}

TEST(Controller, ArmsHoldTheReferencePoseWithTheConfiguredImpedance) {
  Controller ctl(config());
  const StateEstimate e = estimate_with(0.0, 0.0);
  const ControlOutput& out = ctl.step(e, kNoPrediction, 0);
  for (std::size_t a = 0; a < 2; ++a) {
    EXPECT_EQ(out.arm[a].position_rad, e.reference_q_rad[a]);
    EXPECT_EQ(out.arm[a].stiffness_nm_per_rad, config().stiffness_nm_per_rad);
    EXPECT_EQ(out.arm[a].damping_nms_per_rad, config().damping_nms_per_rad);
  }
  // No reference yet: no pose is imposed.
  StateEstimate none;
  const ControlOutput& o2 = ctl.step(none, kNoPrediction, 0);
  EXPECT_EQ(o2.arm[0].stiffness_nm_per_rad, hal::JointArray{});
  EXPECT_EQ(o2.twist_cmd.vx_mps, 0.0);
}

TEST(Controller, FollowMovesTheBaseTowardTheDisplacementRateLimited) {
  ControllerConfig c = config();
  Controller ctl(c);
  const StateEstimate e = estimate_with(0.1, -0.05);
  const double step = c.max_accel_mps2 * c.period_s;
  double prev_speed = 0.0;
  ControlOutput out;
  for (int k = 0; k < 400; ++k) {
    out = ctl.step(e, kNoPrediction, 0);
    const double speed = std::hypot(out.twist_cmd.vx_mps, out.twist_cmd.vy_mps);
    EXPECT_LE(speed - prev_speed, step + 1e-12) << "tick " << k;
    if (k == 0) {
      EXPECT_TRUE(out.rate_limited);
      EXPECT_NEAR(speed, step, 1e-12);
    }
    prev_speed = speed;
  }
  EXPECT_FALSE(out.rate_limited);
  EXPECT_FALSE(out.saturated);
  // Converged to gain * (displacement shrunk by the deadband), in the displacement's direction.
  const double n = std::hypot(0.1, -0.05);
  const double k = (n - c.deadband_m) / n;
  EXPECT_NEAR(out.twist_cmd.vx_mps, 2.0 * 0.1 * k, 1e-9);
  EXPECT_NEAR(out.twist_cmd.vy_mps, 2.0 * -0.05 * k, 1e-9);
  const model::WheelSpeeds w = model::mecanum_inverse(c.geometry, out.twist_cmd);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(out.wheels.velocity_radps[i], w[i]);
  EXPECT_EQ(out.wheels.request, hal::DriveRequest::enable);
  EXPECT_FALSE(out.fallback);  // follow mode never falls back
}

// While the monitor sends zeros (not armed, drives not yet enabled, a stop) the controller is
// told, and its rate limiter starts again from the standing wheels: no step when commands pass.
TEST(Controller, RateLimiterContinuesFromWhatWasCommanded) {
  ControllerConfig c = config();
  Controller ctl(c);
  const StateEstimate e = estimate_with(0.1, -0.05);
  const double step = c.max_accel_mps2 * c.period_s;
  const hal::WheelCommand zero{};
  for (int k = 0; k < 400; ++k) {
    ctl.step(e, kNoPrediction, 0);
    ctl.commanded(zero);
  }
  const ControlOutput& out = ctl.step(e, kNoPrediction, 0);
  EXPECT_NEAR(std::hypot(out.twist_cmd.vx_mps, out.twist_cmd.vy_mps), step, 1e-12);
  // Sent as computed: nothing changes.
  hal::WheelCommand same = out.wheels;
  ctl.commanded(same);
  const ControlOutput& next = ctl.step(e, kNoPrediction, 0);
  EXPECT_NEAR(std::hypot(next.twist_cmd.vx_mps, next.twist_cmd.vy_mps), 2 * step, 1e-12);
}

// A late tick: the estimator bridged 3 periods, so the change allowed is 3 periods' worth
// (the acceleration, not the per-tick step, is what is limited). After a gap it could not bridge
// (history reset) the limiter allows one period only.
TEST(Controller, RateLimitUsesTheTimeThatPassed) {
  ControllerConfig c = config();
  const double step = c.max_accel_mps2 * c.period_s;
  StateEstimate e = estimate_with(0.1, -0.05);
  Controller late(c);
  e.new_samples = 3;
  const ControlOutput& a = late.step(e, kNoPrediction, 0);
  EXPECT_NEAR(std::hypot(a.twist_cmd.vx_mps, a.twist_cmd.vy_mps), 3 * step, 1e-12);
  e.new_samples = 1;
  const ControlOutput& b = late.step(e, kNoPrediction, 0);
  EXPECT_NEAR(std::hypot(b.twist_cmd.vx_mps, b.twist_cmd.vy_mps), 4 * step, 1e-12);
  Controller reset(c);
  e.new_samples = 1;
  e.history_reset = true;
  const ControlOutput& r = reset.step(e, kNoPrediction, 0);
  EXPECT_NEAR(std::hypot(r.twist_cmd.vx_mps, r.twist_cmd.vy_mps), step, 1e-12);
}

// The acceleration limit holds in the world frame: a constant base-frame command in a turning
// base is a world velocity that turns, i.e. |v| * wz of acceleration, and that counts.
TEST(Controller, RateLimitHoldsInTheWorldFrameWhileTurning) {
  ControllerConfig c = config();  // max_accel 1 m/s^2, gain 2/s
  Controller ctl(c);
  StateEstimate e = estimate_with(0.2, 0.0);  // wants vx = 2 * (0.2 - deadband) = 0.396 m/s
  for (int k = 0; k < 200; ++k) ctl.step(e, kNoPrediction, 0);
  const double v = ctl.output().twist_cmd.vx_mps;
  ASSERT_NEAR(v, 0.396, 1e-12);
  // 0.396 m/s turning at 2 rad/s: 0.79 m/s^2, within the limit: the command is what is wanted.
  e.base_twist.wz_radps = 2.0;
  const ControlOutput& slow = ctl.step(e, kNoPrediction, 0);
  EXPECT_FALSE(slow.rate_limited);
  EXPECT_NEAR(slow.twist_cmd.vx_mps, v, 1e-12);
  // At 5 rad/s it is 1.98 m/s^2: limited, and the change against the last command as seen from
  // the turned base is one period's worth of max_accel.
  e.base_twist.wz_radps = 5.0;
  const model::BaseTwist before = ctl.output().twist_cmd;
  const ControlOutput& fast = ctl.step(e, kNoPrediction, 0);
  EXPECT_TRUE(fast.rate_limited);
  const double turn = -5.0 * c.period_s;
  const double px = std::cos(turn) * before.vx_mps - std::sin(turn) * before.vy_mps;
  const double py = std::sin(turn) * before.vx_mps + std::cos(turn) * before.vy_mps;
  EXPECT_NEAR(std::hypot(fast.twist_cmd.vx_mps - px, fast.twist_cmd.vy_mps - py),
              c.max_accel_mps2 * c.period_s, 1e-12);
}

TEST(Controller, FollowSaturatesAtMaxSpeedAndYawRate) {
  ControllerConfig c = config();
  c.max_wheel_speed_radps = 100.0;  // only the speed and yaw-rate limits here
  Controller ctl(c);
  const StateEstimate e = estimate_with(1.0, 1.0, 1.0);
  ControlOutput out;
  for (int k = 0; k < 1000; ++k) out = ctl.step(e, kNoPrediction, 0);
  EXPECT_TRUE(out.saturated);
  // One limit binds, the other is met: the whole twist is scaled by one factor.
  const double speed = std::hypot(out.twist_cmd.vx_mps, out.twist_cmd.vy_mps);
  EXPECT_LE(speed, c.max_speed_mps + 1e-12);
  EXPECT_LE(std::fabs(out.twist_cmd.wz_radps), c.max_yaw_rate_radps + 1e-12);
  EXPECT_TRUE(std::fabs(speed - c.max_speed_mps) < 1e-9 ||
              std::fabs(out.twist_cmd.wz_radps - c.max_yaw_rate_radps) < 1e-9);
  // direction kept: parallel to the displacement the feedback acted on
  EXPECT_NEAR(
      out.twist_cmd.vx_mps * out.displacement_m[1] - out.twist_cmd.vy_mps * out.displacement_m[0],
      0.0, 1e-12);
  EXPECT_GT(out.twist_cmd.wz_radps, 0.0);
  // Dropping the displacement decelerates at the acceleration limit, not in one step.
  const ControlOutput before = out;
  out = ctl.step(estimate_with(0.0, 0.0), kNoPrediction, 0);
  EXPECT_TRUE(out.rate_limited);
  EXPECT_LT(std::hypot(out.twist_cmd.vx_mps, out.twist_cmd.vy_mps), speed);
  EXPECT_GE(std::hypot(out.twist_cmd.vx_mps, out.twist_cmd.vy_mps),
            speed - c.max_accel_mps2 * c.period_s - 1e-12);
  EXPECT_GE(out.twist_cmd.wz_radps,
            before.twist_cmd.wz_radps - c.max_yaw_accel_radps2 * c.period_s - 1e-12);
}

// The regression behind rotate_ccw/rotate_cw ending in gripper_displacement_limit: with the yaw
// rate cut on its own, the sideways part of a turn about the handle kept its full size, so the
// base slid sideways faster than it turned and swung the grippers further off their start
// pose. A saturated turn must stay a turn about the handle, only slower.
TEST(Controller, SaturatedTurnKeepsTheCentreOfRotationAtTheHandle) {
  ControllerConfig c = config();
  c.gain_xy_per_s = c.gain_yaw_per_s = 6.0;
  c.max_speed_mps = 1.3;
  c.max_yaw_rate_radps = 0.8;
  Controller ctl(c);
  const double dyaw = 0.3;  // 6 * 0.3 = 1.8 rad/s wanted: the yaw-rate limit binds
  const StateEstimate e = estimate_with(0.0, 0.0, dyaw);
  ControlOutput out;
  for (int k = 0; k < 2000; ++k) out = ctl.step(e, kNoPrediction, 0);
  ASSERT_TRUE(out.saturated);
  EXPECT_NEAR(out.twist_cmd.wz_radps, c.max_yaw_rate_radps, 1e-9);
  // Unsaturated, the feedback (gain * rigid displacement) turns about a point; the command
  // must turn about the same point: centre = (-vy, vx) / wz in the base frame.
  const model::BaseTwist& fb = out.feedback;
  const model::BaseTwist& cmd = out.twist_cmd;
  EXPECT_NEAR(-cmd.vy_mps / cmd.wz_radps, -fb.vy_mps / fb.wz_radps, 1e-9);
  EXPECT_NEAR(cmd.vx_mps / cmd.wz_radps, fb.vx_mps / fb.wz_radps, 1e-9);
  // ... which for a pure turn of the gripper line is near the handle (0.7 m ahead), not the base
  // centre (a per-component cut would give |vy| = 1.3 m/s at 0.8 rad/s: centre 1.6 m ahead).
  EXPECT_NEAR(-cmd.vy_mps / cmd.wz_radps, kP0x, 0.05);
  EXPECT_LT(std::fabs(cmd.vy_mps), kP0x * c.max_yaw_rate_radps * 1.1);
}

TEST(Controller, WheelSpeedLimitScalesTheWholeTwist) {
  ControllerConfig c = config();
  c.max_speed_mps = 1.3;
  c.max_yaw_rate_radps = 0.8;
  c.max_accel_mps2 = 100.0;
  c.max_yaw_accel_radps2 = 100.0;
  c.max_wheel_speed_radps = 6.0;
  EXPECT_GT(envelope_wheel_speed_radps(c), c.max_wheel_speed_radps);
  Controller ctl(c);
  const StateEstimate e = estimate_with(0.2, 0.1, 0.2);
  ControlOutput out;
  for (int k = 0; k < 100; ++k) out = ctl.step(e, kNoPrediction, 0);
  EXPECT_TRUE(out.saturated);
  double peak = 0.0;
  for (double w : out.wheels.velocity_radps) peak = std::max(peak, std::fabs(w));
  EXPECT_NEAR(peak, c.max_wheel_speed_radps, 1e-9);
  // same ratios as the unlimited feedback
  EXPECT_NEAR(out.twist_cmd.vx_mps * out.feedback.wz_radps,
              out.twist_cmd.wz_radps * out.feedback.vx_mps, 1e-9);
  EXPECT_NEAR(out.twist_cmd.vy_mps * out.feedback.wz_radps,
              out.twist_cmd.wz_radps * out.feedback.vy_mps, 1e-9);
  c.max_wheel_speed_radps = 0.0;
  EXPECT_NE(std::string(validate(c)).find("max_wheel_speed_radps"), std::string::npos);
}

TEST(Controller, DeadbandAndYawSign) {
  Controller ctl(config());
  ControlOutput out;
  for (int k = 0; k < 100; ++k) out = ctl.step(estimate_with(0.0015, 0.0), kNoPrediction, 0);
  EXPECT_EQ(out.twist_cmd.vx_mps, 0.0);
  for (int k = 0; k < 100; ++k) out = ctl.step(estimate_with(0.0, 0.0, 0.002), kNoPrediction, 0);
  EXPECT_EQ(out.twist_cmd.vy_mps, 0.0);  // 0.7 m * 0.002 rad = 1.4 mm < 2 mm
  EXPECT_EQ(out.twist_cmd.wz_radps, 0.0);
  for (int k = 0; k < 300; ++k) out = ctl.step(estimate_with(0.0, 0.0, 0.1), kNoPrediction, 0);
  EXPECT_NEAR(out.twist_cmd.wz_radps, 2.0 * (0.1 - 0.005), 1e-9);  // CCW line -> CCW base
  // ... about the handle, not about the base centre: the base also slides to -y.
  EXPECT_NEAR(out.displacement_m[0], kP0x * (1 - std::cos(0.1)), 1e-12);
  EXPECT_NEAR(out.displacement_m[1], -kP0x * std::sin(0.1), 1e-12);
  EXPECT_LT(out.twist_cmd.vy_mps, -0.1);
  // Invalid arm readings: no feedback from stale displacements.
  StateEstimate bad = estimate_with(0.3, 0.0);
  bad.arms_valid = false;
  for (int k = 0; k < 400; ++k) out = ctl.step(bad, kNoPrediction, 0);
  EXPECT_EQ(out.twist_cmd.vx_mps, 0.0);
}

// A point-mass picture of the task: the human holds the handle and walks at v; the displacement
// the controller sees is handle - base. Follow needs a standing displacement v / gain to move
// at v; intent's feed-forward of the (here perfect) prediction removes it.
double steady_lag(ControlMode mode) {
  ControllerConfig c = config(mode);
  Controller ctl(c);
  const double v = 0.4;
  double base_x = 0.0;
  double handle_x = 0.0;
  double lag = 0.0;
  for (int k = 0; k < 2000; ++k) {
    handle_x += v * c.period_s;
    lag = handle_x - base_x;  // what the controller sees this tick
    StateEstimate e = estimate_with(lag, 0.0);
    e.sample[0] = static_cast<float>(v);
    const ControlOutput& out = ctl.step(e, constant_prediction(static_cast<float>(v), 0.0f), 50);
    base_x += out.twist_cmd.vx_mps * c.period_s;
    if (mode == ControlMode::intent && k > 10) {
      EXPECT_TRUE(out.feedforward_used);
    }
  }
  return lag;
}

TEST(Controller, FollowConvergesAndIntentRemovesTheSteadyLag) {
  const double follow = steady_lag(ControlMode::follow);
  const double intent = steady_lag(ControlMode::intent);
  EXPECT_NEAR(follow, 0.4 / 2.0 + 0.002, 1e-3);  // v / gain (+ deadband)
  EXPECT_LT(std::fabs(intent), 0.0025);          // within the deadband
}

// The human turned the table about the handle and holds it there. A kinematic base driven by the
// command must end up turned by the same angle with the handle back at its start pose in the base
// frame, and on the way the handle must not be dragged far from where the human holds it.
TEST(Controller, FollowRestoresTheHandlePoseAfterATurn) {
  ControllerConfig c = config();
  c.gain_yaw_per_s = 2.0;
  Controller ctl(c);
  const double turn = 0.4;
  const double hx = kP0x;  // handle (world), base starts at the origin with yaw 0
  const double hy = kP0y;
  double bx = 0.0, by = 0.0, byaw = 0.0;
  double worst = 0.0;
  for (int k = 0; k < 2000; ++k) {
    // handle in the base frame, and its displacement from the start pose
    const double cb = std::cos(byaw), sb = std::sin(byaw);
    const double px = cb * (hx - bx) + sb * (hy - by);
    const double py = -sb * (hx - bx) + cb * (hy - by);
    const StateEstimate e = estimate_with(px - kP0x, py - kP0y, turn - byaw);
    worst = std::max(worst, std::hypot(px - kP0x, py - kP0y));
    const ControlOutput& out = ctl.step(e, kNoPrediction, 0);
    const model::BaseTwist& t = out.twist_cmd;
    bx += (cb * t.vx_mps - sb * t.vy_mps) * c.period_s;
    by += (sb * t.vx_mps + cb * t.vy_mps) * c.period_s;
    byaw += t.wz_radps * c.period_s;
  }
  EXPECT_NEAR(byaw, turn, c.deadband_rad + 1e-6);
  const double cb = std::cos(byaw), sb = std::sin(byaw);
  EXPECT_NEAR(cb * (hx - bx) + sb * (hy - by), kP0x, 0.01);
  EXPECT_NEAR(-sb * (hx - bx) + cb * (hy - by), kP0y, 0.01);
  // Rotating about the base centre instead would swing the handle by ~kP0x * turn = 0.28 m.
  EXPECT_LT(worst, 0.05);
}

TEST(Controller, IntentFeedForwardIsRotatedIntoTheBaseFrame) {
  ControllerConfig c = config(ControlMode::intent);
  c.ff_gain = 0.5;
  Controller ctl(c);
  StateEstimate e = estimate_with(0.0, 0.0);
  e.base_pose.yaw_rad = kPi / 2;  // base x points along world y
  e.sample[0] = 0.6f;
  const ControlOutput& out = ctl.step(e, constant_prediction(0.6f, 0.0f), 50);
  ASSERT_TRUE(out.feedforward_used);
  EXPECT_NEAR(out.feedforward.vx_mps, 0.0, 1e-7);
  EXPECT_NEAR(out.feedforward.vy_mps, -0.3, 1e-7);  // world +x is base -y
}

TEST(Controller, IntentUsesTheConfiguredRowsOnly) {
  ControllerConfig c = config(ControlMode::intent);
  Controller ctl(c);
  StateEstimate e = estimate_with(0.0, 0.0);
  e.sample[0] = 0.3f;
  est::Prediction p = constant_prediction(0.0f, 0.0f);
  for (int h = 5; h < 10; ++h) p[static_cast<std::size_t>(h)][0] = 0.2f + 0.02f * (h - 5);
  p[20][0] = kNaNf;  // beyond the horizon used: ignored
  const ControlOutput& out = ctl.step(e, p, 50);
  ASSERT_TRUE(out.feedforward_used);
  EXPECT_NEAR(out.feedforward.vx_mps, 0.24, 1e-6);  // mean of rows 5..9 (steps 6..10)
}

struct FallbackCase {
  const char* name;
  est::Prediction prediction;
  int steps;
  float measured_vx;
  bool estimate_valid;
  FallbackReason expected;
};

TEST(Controller, IntentFallsBackToFollowWhenThePredictionIsNotTrustworthy) {
  est::Prediction nan_row = constant_prediction(0.3f, 0.0f);
  nan_row[7][4] = kNaNf;  // an acceleration channel of a used row
  est::Prediction inf_row = constant_prediction(0.3f, 0.0f);
  inf_row[9][1] = std::numeric_limits<float>::infinity();
  const FallbackCase cases[] = {
      {"nan", nan_row, 50, 0.3f, true, FallbackReason::non_finite},
      {"inf", inf_row, 50, 0.3f, true, FallbackReason::non_finite},
      {"range", constant_prediction(1.2f, 1.2f), 50, 1.6f, true, FallbackReason::out_of_range},
      {"disagree", constant_prediction(0.5f, 0.0f), 50, -0.3f, true, FallbackReason::disagreement},
      {"none", constant_prediction(0.3f, 0.0f), 0, 0.3f, true, FallbackReason::no_prediction},
      {"short", constant_prediction(0.3f, 0.0f), 9, 0.3f, true, FallbackReason::no_prediction},
      {"invalid", constant_prediction(0.3f, 0.0f), 50, 0.3f, false,
       FallbackReason::estimate_invalid},
  };
  for (const FallbackCase& fc : cases) {
    Controller intent(config(ControlMode::intent));
    Controller follow(config(ControlMode::follow));
    StateEstimate e = estimate_with(0.05, 0.02);
    e.sample[0] = fc.measured_vx;
    e.valid = fc.estimate_valid;
    const ControlOutput& oi = intent.step(e, fc.prediction, fc.steps);
    const ControlOutput& of = follow.step(e, fc.prediction, fc.steps);
    EXPECT_TRUE(oi.fallback) << fc.name;
    EXPECT_FALSE(oi.feedforward_used) << fc.name;
    EXPECT_EQ(oi.fallback_reason, fc.expected)
        << fc.name << " got " << to_string(oi.fallback_reason);
    EXPECT_EQ(oi.fallback_ticks, 1u) << fc.name;
    // Fallback = exactly the follow command.
    EXPECT_EQ(oi.twist_cmd.vx_mps, of.twist_cmd.vx_mps) << fc.name;
    EXPECT_EQ(oi.twist_cmd.vy_mps, of.twist_cmd.vy_mps) << fc.name;
    EXPECT_EQ(oi.wheels.velocity_radps, of.wheels.velocity_radps) << fc.name;
  }
}

// The intent term pushing the table (the grippers' force along its velocity) is paid from the
// energy tank: 20 N x 0.4 m/s = 8 W, 0.04 J per tick, so the initial 1 J lasts 25 ticks and the
// feed-forward then fades to zero; pulled the other way (the robot holding back against a pull)
// it absorbs energy and is never cut.
TEST(Controller, TheIntentTermIsPaidFromTheEnergyTank) {
  ControllerConfig c = config(ControlMode::intent);
  c.ff_gain = 1.0;
  const est::Prediction p = constant_prediction(0.4f, 0.0f);
  for (double fx : {10.0, -10.0}) {
    Controller ctl(c);
    StateEstimate e = estimate_with(0.0, 0.0);
    e.gripper_force_n[0] = {fx, 0.0, 0.0};
    e.gripper_force_n[1] = {fx, 0.0, 0.0};
    for (int k = 0; k < 24; ++k)
      ASSERT_NEAR(ctl.step(e, p, est::kHorizon).feedforward.vx_mps, 0.4, 1e-6) << k;
    for (int k = 0; k < 20; ++k) ctl.step(e, p, est::kHorizon);
    const ControlOutput& out = ctl.output();
    if (fx > 0) {
      EXPECT_NEAR(out.feedforward.vx_mps, 0.0, 1e-9);
      EXPECT_GT(out.tank.limited_ticks, 0u);
      EXPECT_NEAR(out.tank.delivered_j, c.tank.initial_j, 1e-9);
    } else {
      EXPECT_NEAR(out.feedforward.vx_mps, 0.4, 1e-6);
      EXPECT_EQ(out.tank.limited_ticks, 0u);
      EXPECT_NEAR(out.tank.absorbed_j, 44 * 8.0 * c.period_s, 1e-6);
    }
  }
  // No valid force reading: nothing is paid for.
  Controller blind(c);
  StateEstimate e = estimate_with(0.0, 0.0);
  e.forces_valid = false;
  EXPECT_EQ(blind.step(e, p, est::kHorizon).feedforward.vx_mps, 0.0);
}

TEST(Controller, FallbacksAreCountedInTicksAndEvents) {
  Controller ctl(config(ControlMode::intent));
  StateEstimate e = estimate_with(0.0, 0.0);
  e.sample[0] = 0.3f;
  const est::Prediction good = constant_prediction(0.3f, 0.0f);
  const est::Prediction bad = constant_prediction(kNaNf, 0.0f);
  const est::Prediction* seq[] = {&bad, &bad, &bad, &good, &bad, &bad, &good, &good};
  ControlOutput out;
  for (const est::Prediction* p : seq) out = ctl.step(e, *p, 50);
  EXPECT_EQ(out.fallback_ticks, 5u);
  EXPECT_EQ(out.fallback_events, 2u);
  EXPECT_FALSE(out.fallback);
  ctl.reset();
  EXPECT_EQ(ctl.output().fallback_ticks, 0u);
}

TEST(Controller, PredictionFinite) {
  est::Prediction p = constant_prediction(0.1f, 0.1f);
  EXPECT_TRUE(prediction_finite(p, 50));
  p[49][5] = kNaNf;
  EXPECT_FALSE(prediction_finite(p, 50));
  EXPECT_TRUE(prediction_finite(p, 49));
  EXPECT_TRUE(prediction_finite(p, 0));
}

}  // namespace
}  // namespace tandem::ctrl
