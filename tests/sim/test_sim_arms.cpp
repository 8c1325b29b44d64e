#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "hal/sim/sim_arms.hpp"
#include "hal/sim/sim_clock.hpp"
#include "hal/sim/sim_world.hpp"
#include "model/baxter_kinematics.hpp"

namespace tandem::sim {
namespace {

constexpr double kDt = 0.0005;

std::array<model::JointVector, hal::kArms> nominal() {
  return {nominal_arm_configuration(model::Arm::left),
          nominal_arm_configuration(model::Arm::right)};
}

hal::JointCommand command(const model::JointVector& q, double k, double d) {
  hal::JointCommand c;
  for (int j = 0; j < hal::kJointsPerArm; ++j) {
    const auto i = static_cast<std::size_t>(j);
    c.position_rad[i] = q(j);
    c.stiffness_nm_per_rad[i] = k;
    c.damping_nms_per_rad[i] = d;
  }
  return c;
}

void run(SimArms& arms, double seconds, const std::array<model::JointVector, hal::kArms>& tau) {
  const int n = static_cast<int>(std::lround(seconds / kDt));
  for (int i = 0; i < n; ++i) arms.step(kDt, tau);
}

const std::array<model::JointVector, hal::kArms> kNoTorque{model::JointVector::Zero(),
                                                           model::JointVector::Zero()};

TEST(SimArms, TracksASetPoint) {
  SimClock clock;
  SimArms arms(clock, SimArmsConfig{}, nominal());
  model::JointVector target = nominal()[1];
  target(1) += 0.2;
  target(3) -= 0.15;
  target(5) += 0.1;
  ASSERT_EQ(arms.write(1, command(target, 60.0, 8.0)), hal::Status::ok);
  run(arms, 0.05, kNoTorque);
  // Moving, but not there yet: the response has dynamics.
  EXPECT_GT((arms.position_rad(1) - nominal()[1]).norm(), 0.01);
  EXPECT_GT((arms.position_rad(1) - target).norm(), 0.05);
  run(arms, 3.0, kNoTorque);
  EXPECT_LT((arms.position_rad(1) - target).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_LT(arms.velocity_radps(1).norm(), 1e-3);
  // The other arm held its start pose.
  EXPECT_LT((arms.position_rad(0) - nominal()[0]).norm(), 1e-9);
}

// With the table pulling F on the gripper, the arm settles where K dq = J^T F, i.e. the gripper
// moves by J K^-1 J^T F: along F (the compliance is positive definite) and by that amount.
TEST(SimArms, JacobianTransposeForcePullsGripperAlongForce) {
  SimClock clock;
  SimArms arms(clock, SimArmsConfig{}, nominal());
  const double k = 150.0;  // stiff enough that the deflection (~1 cm) stays near-linear
  const model::JointVector q0 = nominal()[1];
  ASSERT_EQ(arms.write(1, command(q0, k, 10.0)), hal::Status::ok);
  const model::Arm arm = model::Arm::right;
  const double off = model::kGripperOffsetShortM;
  for (const Eigen::Vector3d& f : {Eigen::Vector3d(5, 0, 0), Eigen::Vector3d(0, -5, 0),
                                   Eigen::Vector3d(0, 0, -5), Eigen::Vector3d(2, 3, 3)}) {
    SimArms a = arms;
    // Re-evaluate J^T F as the arm moves, as the world does.
    for (int i = 0; i < 8000; ++i) {
      const model::Jacobian6x7 j = model::gripper_jacobian(arm, a.position_rad(1), off);
      a.step(kDt, {model::JointVector::Zero(), j.topRows<3>().transpose() * f});
    }
    const Eigen::Vector3d dx = model::gripper_pose(arm, a.position_rad(1), off).position_m -
                               model::gripper_pose(arm, q0, off).position_m;
    const model::Jacobian6x7 j0 = model::gripper_jacobian(arm, q0, off);
    const Eigen::Vector3d expected = j0.topRows<3>() * j0.topRows<3>().transpose() * f / k;
    EXPECT_GT(dx.dot(f), 0.0);
    EXPECT_LT((dx - expected).norm(), 0.1 * expected.norm()) << dx.transpose() << " vs "
                                                             << expected.transpose();
  }
}

TEST(SimArms, EffortIsTheImpedanceTorque) {
  SimClock clock;
  SimArms arms(clock, SimArmsConfig{}, nominal());
  model::JointVector target = nominal()[0];
  target(0) += 0.3;
  ASSERT_EQ(arms.write(0, command(target, 50.0, 5.0)), hal::Status::ok);
  run(arms, 0.1, kNoTorque);
  hal::JointState s;
  ASSERT_EQ(arms.read(0, s), hal::Status::ok);
  const model::JointVector& qref = arms.reference_rad(0);
  for (int j = 0; j < hal::kJointsPerArm; ++j) {
    const auto i = static_cast<std::size_t>(j);
    const double expected = 50.0 * (qref(j) - s.position_rad[i]) - 5.0 * s.velocity_radps[i];
    EXPECT_NEAR(s.effort_nm[i], expected, 1e-12) << j;
  }
  EXPECT_GT(s.effort_nm[0], 1.0);
}

TEST(SimArms, ReadStampsComeFromTheClock) {
  SimClock clock(1'000'000, 7'000'000);
  SimArms arms(clock, SimArmsConfig{}, nominal());
  hal::JointState s;
  ASSERT_EQ(arms.read(0, s), hal::Status::ok);
  EXPECT_EQ(s.stamp_ns, 7'000'000);
  clock.sleep_until_ns(12'000'000);
  ASSERT_EQ(arms.read(1, s), hal::Status::ok);
  EXPECT_EQ(s.stamp_ns, 12'000'000);
}

TEST(SimArms, FaultInjection) {
  SimClock clock;
  SimArms arms(clock, SimArmsConfig{}, nominal());
  hal::JointState s;
  arms.set_nan_fault(1, 3);
  ASSERT_EQ(arms.read(1, s), hal::Status::ok);  // the backend does not know; the monitor must
  EXPECT_TRUE(std::isnan(s.position_rad[3]));
  EXPECT_TRUE(std::isfinite(s.position_rad[2]));
  ASSERT_EQ(arms.read(0, s), hal::Status::ok);
  EXPECT_TRUE(std::isfinite(s.position_rad[3]));
  arms.set_nan_fault(1, -1);

  clock.sleep_until_ns(5'000'000);
  arms.set_stale_fault(0, true);
  model::JointVector target = nominal()[0];
  target(0) += 0.2;
  ASSERT_EQ(arms.write(0, command(target, 50.0, 5.0)), hal::Status::ok);
  run(arms, 0.2, kNoTorque);
  clock.sleep_until_ns(10'000'000);
  EXPECT_EQ(arms.read(0, s), hal::Status::stale);
  EXPECT_EQ(s.stamp_ns, 5'000'000);
  EXPECT_DOUBLE_EQ(s.position_rad[0], nominal()[0](0));  // frozen, though the arm moved
  arms.set_stale_fault(0, false);
  ASSERT_EQ(arms.read(0, s), hal::Status::ok);
  EXPECT_EQ(s.stamp_ns, 10'000'000);
  EXPECT_GT(s.position_rad[0], nominal()[0](0) + 0.05);

  arms.set_read_failure(1, true);
  s.stamp_ns = -1;
  EXPECT_EQ(arms.read(1, s), hal::Status::failed);
  EXPECT_EQ(s.stamp_ns, -1);  // untouched
  arms.clear_faults();
  EXPECT_EQ(arms.read(1, s), hal::Status::ok);
}

TEST(SimArms, RejectsBadCommandsAndKeepsThePreviousOne) {
  SimClock clock;
  SimArms arms(clock, SimArmsConfig{}, nominal());
  hal::JointState s;
  EXPECT_EQ(arms.read(2, s), hal::Status::invalid_arg);
  EXPECT_EQ(arms.read(-1, s), hal::Status::invalid_arg);
  const hal::JointCommand good = command(nominal()[1], 40.0, 4.0);
  EXPECT_EQ(arms.write(5, good), hal::Status::invalid_arg);
  ASSERT_EQ(arms.write(1, good), hal::Status::ok);
  hal::JointCommand bad = good;
  bad.position_rad[2] = std::nan("");
  EXPECT_EQ(arms.write(1, bad), hal::Status::invalid_arg);
  bad = good;
  bad.stiffness_nm_per_rad[0] = -1.0;
  EXPECT_EQ(arms.write(1, bad), hal::Status::invalid_arg);
  bad = good;
  bad.damping_nms_per_rad[6] = INFINITY;
  EXPECT_EQ(arms.write(1, bad), hal::Status::invalid_arg);
  EXPECT_EQ(arms.writes(1), 1u);
  run(arms, 0.5, kNoTorque);
  EXPECT_LT((arms.position_rad(1) - nominal()[1]).norm(), 1e-9);
}

TEST(SimArms, RespectsVelocityAndPositionLimits) {
  SimClock clock;
  SimArms arms(clock, SimArmsConfig{}, nominal());
  const model::JointLimits& lim = model::baxter_joint_limits();
  model::JointVector target = nominal()[1];
  target(3) = 10.0;  // far beyond e1's upper limit: clamped to it
  ASSERT_EQ(arms.write(1, command(target, 200.0, 1.0)), hal::Status::ok);
  double peak = 0.0;
  for (int i = 0; i < 6000; ++i) {
    arms.step(kDt, kNoTorque);
    peak = std::max(peak, std::abs(arms.velocity_radps(1)(3)));
    ASSERT_LE(arms.position_rad(1)(3), lim.upper_rad[3]);
  }
  EXPECT_LE(peak, lim.velocity_radps[3] + 1e-12);
  EXPECT_GT(peak, 0.9 * lim.velocity_radps[3]);
  EXPECT_NEAR(arms.position_rad(1)(3), lim.upper_rad[3], 1e-3);
}

TEST(SimArms, ConfigValidation) {
  EXPECT_EQ(validate(SimArmsConfig{}), nullptr);
  SimArmsConfig c;
  c.inertia_kgm2[4] = 0.0;
  EXPECT_NE(validate(c), nullptr);
  c = SimArmsConfig{};
  c.setpoint_time_constant_s = std::nan("");
  EXPECT_NE(validate(c), nullptr);
}

}  // namespace
}  // namespace tandem::sim
