#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "control/state_estimator.hpp"
#include "model/baxter_kinematics.hpp"
#include "model/mecanum.hpp"

namespace tandem::ctrl {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDt = 0.005;
constexpr std::int64_t kDtNs = 5'000'000;

// A plausible hold pose (right arm mirrored about the base x-z plane).
const hal::JointArray kLeftQ0{0.35, -0.45, -0.2, 1.3, 0.1, 0.75, 0.0};
const hal::JointArray kRightQ0{-0.35, -0.45, 0.2, 1.3, -0.1, 0.75, 0.0};

StateEstimatorConfig config() {
  StateEstimatorConfig c;
  c.geometry = model::MecanumGeometry{0.0762, 0.25, 0.28};
  return c;
}

Vec3 gripper(int arm, const hal::JointArray& q) {
  const model::ArmPose p = model::gripper_pose(
      static_cast<model::Arm>(arm), model::to_joint_vector(q), config().gripper_offset_m);
  return {p.position_m.x(), p.position_m.y(), p.position_m.z()};
}

// Exact pose for a constant base-frame twist started at the origin.
PlanarPose arc(const model::BaseTwist& t, double time_s) {
  const double w = t.wz_radps;
  const double th = w * time_s;
  if (std::fabs(w) < 1e-12) return {t.vx_mps * time_s, t.vy_mps * time_s, 0.0};
  return {(std::sin(th) * t.vx_mps + (std::cos(th) - 1.0) * t.vy_mps) / w,
          ((1.0 - std::cos(th)) * t.vx_mps + std::sin(th) * t.vy_mps) / w, th};
}

struct Motion {
  model::BaseTwist twist{};
  double arm_amp_rad = 0.0;  // on s0 and e1 of both arms
  double arm_hz = 0.3;

  hal::JointArray q(int arm, double t) const {
    hal::JointArray q = arm == 0 ? kLeftQ0 : kRightQ0;
    const double d = arm_amp_rad * std::sin(2.0 * kPi * arm_hz * t);
    q[0] += d;
    q[3] += 0.5 * d;
    return q;
  }
  // Ground truth: the handle (mid-point of the grippers) in the world.
  Vec3 handle(double t) const {
    const Vec3 l = gripper(0, q(0, t));
    const Vec3 r = gripper(1, q(1, t));
    const double mx = 0.5 * (l[0] + r[0]);
    const double my = 0.5 * (l[1] + r[1]);
    const PlanarPose p = arc(twist, t);
    const double c = std::cos(p.yaw_rad);
    const double s = std::sin(p.yaw_rad);
    return {p.x_m + c * mx - s * my, p.y_m + s * mx + c * my, 0.5 * (l[2] + r[2])};
  }
  Vec3 handle_velocity(double t) const {
    const double h = 1e-4;
    const Vec3 a = handle(t - h);
    const Vec3 b = handle(t + h);
    return {(b[0] - a[0]) / (2 * h), (b[1] - a[1]) / (2 * h), (b[2] - a[2]) / (2 * h)};
  }
  SensorFrame frame(std::int64_t tick) const {
    const double t = static_cast<double>(tick) * kDt;
    SensorFrame f;
    f.now_ns = tick * kDtNs;
    for (int a = 0; a < hal::kArms; ++a) {
      const auto i = static_cast<std::size_t>(a);
      f.arm_status[i] = hal::Status::ok;
      f.arm[i].stamp_ns = f.now_ns;
      f.arm[i].position_rad = q(a, t);
    }
    f.base_status = hal::Status::ok;
    f.base.stamp_ns = f.now_ns;
    f.base.velocity_radps = model::mecanum_inverse(config().geometry, twist);
    return f;
  }
};

TEST(StateEstimator, ConfigValidationNamesTheField) {
  StateEstimatorConfig c = config();
  EXPECT_EQ(validate(c), nullptr);
  c.gripper_offset_m = -1.0;
  ASSERT_NE(validate(c), nullptr);
  EXPECT_NE(std::string(validate(c)).find("gripper_offset_m"), std::string::npos);
  c = config();
  c.max_odometry_step_s = 0.001;
  EXPECT_NE(std::string(validate(c)).find("max_odometry_step_s"), std::string::npos);
  c = config();
  c.geometry.wheel_radius_m = 0.0;
  EXPECT_NE(std::string(validate(c)).find("geometry"), std::string::npos);
}

TEST(StateEstimator, BecomesValidOnlyAfterTheFilterWarmsUp) {
  StateEstimator se(config());
  const Motion m;
  const est::CausalFilter3 reference_filter(config().filter);
  const std::int64_t warm = reference_filter.warmup_samples();
  for (std::int64_t k = 0; k < warm + 5; ++k) {
    const StateEstimate& e = se.update(m.frame(k));
    EXPECT_TRUE(e.arms_valid);
    EXPECT_TRUE(e.odometry_valid);
    EXPECT_TRUE(e.reference_set);
    EXPECT_EQ(e.valid, k + 1 >= warm) << "tick " << k;
  }
}

// Rotating, translating base and moving arms: the handle position follows the analytic truth,
// and the velocity is the truth delayed by the causal filter's documented delay.
TEST(StateEstimator, RecoversKnownBaseAndGripperMotion) {
  StateEstimator se(config());
  Motion m;
  m.twist = model::BaseTwist{0.3, -0.1, 0.25};
  m.arm_amp_rad = 0.15;
  const est::CausalFilter3 f(config().filter);
  const double delay = f.velocity_delay_s();
  double worst_pos = 0.0;
  double worst_vel = 0.0;
  for (std::int64_t k = 0; k <= 1200; ++k) {
    const StateEstimate& e = se.update(m.frame(k));
    const double t = static_cast<double>(k) * kDt;
    const Vec3 truth = m.handle(t);
    for (std::size_t i = 0; i < 3; ++i) {
      worst_pos = std::max(worst_pos, std::fabs(e.table_position_m[i] - truth[i]));
    }
    if (k > 200) {
      const Vec3 v = m.handle_velocity(t - delay);
      for (std::size_t i = 0; i < 3; ++i) {
        worst_vel = std::max(worst_vel, std::fabs(static_cast<double>(e.sample[i]) - v[i]));
      }
    }
    if (k == 1200) {
      const PlanarPose p = arc(m.twist, t);
      EXPECT_NEAR(e.base_pose.x_m, p.x_m, 1e-6);
      EXPECT_NEAR(e.base_pose.y_m, p.y_m, 1e-6);
      EXPECT_NEAR(e.base_pose.yaw_rad, std::remainder(p.yaw_rad, 2 * kPi), 1e-9);
      EXPECT_NEAR(e.base_twist.vx_mps, 0.3, 1e-12);
      EXPECT_NEAR(e.base_twist.vy_mps, -0.1, 1e-12);
      EXPECT_NEAR(e.base_twist.wz_radps, 0.25, 1e-12);
    }
  }
  EXPECT_LT(worst_pos, 1e-5);
  // Speeds reach ~0.4 m/s; the delay model is exact at DC only (measured error ~4e-6 m/s; a 1 %
  // yaw-rate error in the odometry gives ~6e-3).
  EXPECT_LT(worst_vel, 1e-3);
}

TEST(StateEstimator, SteadyTranslationGivesExactVelocityAndZeroAcceleration) {
  StateEstimator se(config());
  Motion m;
  m.twist = model::BaseTwist{0.4, 0.2, 0.0};
  StateEstimate e;
  for (std::int64_t k = 0; k <= 400; ++k) e = se.update(m.frame(k));
  EXPECT_NEAR(e.sample[0], 0.4, 1e-5);
  EXPECT_NEAR(e.sample[1], 0.2, 1e-5);
  EXPECT_NEAR(e.sample[2], 0.0, 1e-5);
  for (int i = 3; i < 6; ++i) EXPECT_NEAR(e.sample[static_cast<std::size_t>(i)], 0.0, 1e-3);
  // A pure base motion does not displace the grippers relative to the base.
  EXPECT_NEAR(e.mean_displacement_m[0], 0.0, 1e-12);
  EXPECT_NEAR(e.yaw_displacement_rad, 0.0, 1e-12);
}

// A late tick (the loop skipped periods): the samples in between are bridged, so a steady
// translation keeps its exact velocity through the gap and the filter receives one sample per
// 5 ms. Before, the whole gap's displacement went in as one sample: a velocity spike of k times.
TEST(StateEstimator, LateTicksAreBridgedWithoutAVelocitySpike) {
  StateEstimator se(config());
  Motion m;
  m.twist = model::BaseTwist{0.4, 0.0, 0.0};
  for (std::int64_t k = 0; k <= 400; ++k) ASSERT_EQ(se.update(m.frame(k)).new_samples, 1);
  std::int64_t k = 400;
  for (std::int64_t gap : {2, 3, 10}) {
    k += gap;
    const StateEstimate& e = se.update(m.frame(k));
    EXPECT_FALSE(e.history_reset);
    ASSERT_EQ(e.new_samples, gap);
    EXPECT_TRUE(e.valid);
    for (int i = 0; i < e.new_samples; ++i) {
      EXPECT_NEAR(e.samples[static_cast<std::size_t>(i)][0], 0.4, 1e-5)
          << "gap " << gap << " sample " << i;
      EXPECT_NEAR(e.samples[static_cast<std::size_t>(i)][3], 0.0, 1e-3);  // no acceleration either
    }
    for (int j = 0; j < 20; ++j) EXPECT_NEAR(se.update(m.frame(++k)).sample[0], 0.4, 1e-5);
  }
}

// A gap longer than max_bridged_gap_periods is lost history: the filter restarts (warm-up, not
// valid meanwhile) and history_reset tells the tick to reset the predictor.
TEST(StateEstimator, AGapBeyondTheBridgeRestartsTheFilter) {
  StateEstimatorConfig c = config();
  c.max_bridged_gap_periods = 10;
  c.max_odometry_step_s = 0.2;
  StateEstimator se(c);
  Motion m;
  m.twist = model::BaseTwist{0.4, 0.0, 0.0};
  for (std::int64_t k = 0; k <= 400; ++k) se.update(m.frame(k));
  const StateEstimate& e = se.update(m.frame(420));  // 100 ms late
  EXPECT_TRUE(e.history_reset);
  EXPECT_EQ(e.new_samples, 1);
  EXPECT_FALSE(e.valid);
  EXPECT_FALSE(se.update(m.frame(421)).history_reset);
  const std::int64_t warm = est::CausalFilter3(c.filter).warmup_samples();
  StateEstimate last;
  for (std::int64_t k = 422; k < 420 + warm + 40; ++k) last = se.update(m.frame(k));
  EXPECT_TRUE(last.valid);
  EXPECT_NEAR(last.sample[0], 0.4, 1e-4);
  c.max_bridged_gap_periods = 65;
  EXPECT_NE(std::string(validate(c)).find("max_bridged_gap_periods"), std::string::npos);
}

TEST(StateEstimator, DisplacementIsMeasuredFromTheStartPose) {
  StateEstimator se(config());
  Motion m;
  se.update(m.frame(0));
  EXPECT_EQ(se.estimate().reference_q_rad[0], kLeftQ0);
  EXPECT_EQ(se.estimate().reference_q_rad[1], kRightQ0);
  SensorFrame f = m.frame(1);
  hal::JointArray ql = kLeftQ0;
  hal::JointArray qr = kRightQ0;
  ql[1] += 0.1;  // s1 down: gripper moves
  qr[3] -= 0.1;
  f.arm[0].position_rad = ql;
  f.arm[1].position_rad = qr;
  const StateEstimate& e = se.update(f);
  const Vec3 l0 = gripper(0, kLeftQ0), l1 = gripper(0, ql);
  const Vec3 r0 = gripper(1, kRightQ0), r1 = gripper(1, qr);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(e.gripper_displacement_m[0][i], l1[i] - l0[i], 1e-12);
    EXPECT_NEAR(e.gripper_displacement_m[1][i], r1[i] - r0[i], 1e-12);
    EXPECT_NEAR(e.mean_displacement_m[i], 0.5 * (l1[i] - l0[i] + r1[i] - r0[i]), 1e-12);
  }
  const double yaw0 = std::atan2(r0[1] - l0[1], r0[0] - l0[0]);
  const double yaw1 = std::atan2(r1[1] - l1[1], r1[0] - l1[0]);
  EXPECT_NEAR(e.yaw_displacement_rad, yaw1 - yaw0, 1e-12);
  EXPECT_GT(std::fabs(e.yaw_displacement_rad), 1e-3);  // the asymmetric motion did turn the line

  // capture_reference(): the current pose becomes the new start.
  se.capture_reference();
  const StateEstimate& e2 = se.update(f);
  EXPECT_NEAR(e2.mean_displacement_m[0], 0.0, 1e-12);
  EXPECT_EQ(e2.reference_q_rad[0], ql);
}

// The test pose itself: the yaw of the gripper line is only meaningful if the grippers are apart.
TEST(StateEstimator, SymmetricArmsGiveLeftAboveRight) {
  const Vec3 l = gripper(0, kLeftQ0);
  const Vec3 r = gripper(1, kRightQ0);
  EXPECT_GT(l[1], r[1]);          // left gripper on +y
  EXPECT_NEAR(l[0], r[0], 1e-9);  // mirror pose: same x
  EXPECT_GT(l[0], 0.3);           // in front of the robot
}

TEST(StateEstimator, BadReadingsClearTheFlagsAndHoldThePose) {
  StateEstimator se(config());
  Motion m;
  m.twist = model::BaseTwist{0.2, 0.0, 0.0};
  for (std::int64_t k = 0; k < 50; ++k) se.update(m.frame(k));
  const double x_before = se.estimate().base_pose.x_m;

  SensorFrame f = m.frame(50);
  f.base.velocity_radps[2] = std::nan("");
  const StateEstimate& e = se.update(f);
  EXPECT_FALSE(e.odometry_valid);
  EXPECT_FALSE(e.valid);
  EXPECT_EQ(e.base_pose.x_m, x_before);

  f = m.frame(51);
  f.arm_status[1] = hal::Status::failed;
  const StateEstimate& e2 = se.update(f);
  EXPECT_FALSE(e2.arms_valid);
  EXPECT_FALSE(e2.valid);
  EXPECT_TRUE(e2.odometry_valid);

  f = m.frame(52);
  f.arm[0].position_rad[4] = std::nan("");
  EXPECT_FALSE(se.update(f).arms_valid);

  // A long gap in the wheel stamps is not integrated as one huge step.
  f = m.frame(200);
  const double x_gap = se.estimate().base_pose.x_m;
  const StateEstimate& e3 = se.update(f);
  EXPECT_FALSE(e3.odometry_valid);
  EXPECT_EQ(e3.base_pose.x_m, x_gap);
  const StateEstimate& e4 = se.update(m.frame(201));
  EXPECT_TRUE(e4.odometry_valid);
  EXPECT_NEAR(e4.base_pose.x_m, x_gap + 0.2 * kDt, 1e-12);
}

TEST(StateEstimator, ResetStartsOver) {
  StateEstimator se(config());
  Motion m;
  m.twist = model::BaseTwist{0.2, 0.1, 0.1};
  for (std::int64_t k = 0; k < 100; ++k) se.update(m.frame(k));
  EXPECT_GT(se.estimate().base_pose.x_m, 0.05);
  se.reset();
  EXPECT_FALSE(se.estimate().reference_set);
  const StateEstimate& e = se.update(m.frame(100));
  EXPECT_EQ(e.base_pose.x_m, 0.0);
  EXPECT_FALSE(e.filter_ready);
  EXPECT_EQ(e.updates, 1u);
}

}  // namespace
}  // namespace tandem::ctrl
