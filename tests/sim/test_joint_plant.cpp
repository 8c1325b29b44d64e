// The joint plant (hal/sim/joint_plant.hpp) under the firmware's joint master: CanopenArmJoints
// in torque mode over allocation-free in-memory buses, the joints emulated DriveEmulators wired by
// JointDriveSim (what tandem-drive-sim runs), gravity and a push from the plant. Gravity
// compensation holds the arm, no compensation lets it sag, a push moves the gripper along the
// push, the plant does not allocate; and the wiring refuses bad bus specs by name.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "hal/sim/joint_plant.hpp"
#include "hal/sim/sim_world.hpp"
#include "model/baxter_dynamics.hpp"
#include "sim/joint_plant_rig.hpp"
#include "support/alloc_counter.hpp"

namespace tandem::sim {
namespace {

using namespace joint_rig;

TEST(JointPlant, GravityCompensationHoldsTheArmAndItsAbsenceLetsItSag) {
  Rig held(false);
  ASSERT_TRUE(held.start());
  held.run_s(2.0);
  Rig sagging(false);
  sagging.compensate = false;
  ASSERT_TRUE(sagging.start());
  sagging.run_s(2.0);
  for (int a = 0; a < hal::kArms; ++a) {
    for (int j = 0; j < kJ; ++j) {
      ASSERT_EQ(held.arms->joint_status(a, j).state, hal::DriveState::operation_enabled);
      ASSERT_EQ(sagging.arms->joint_status(a, j).state, hal::DriveState::operation_enabled);
    }
  }
  // The plant really pulls: the held arm's drives make the gravity torque (0x6077 ~ g).
  const model::JointVector g0 =
      model::gravity_torque_nm(model::Arm::left, nominal_arm_configuration(model::Arm::left));
  EXPECT_NEAR(held.st[0].effort_nm[1], g0(1), 0.05 * std::fabs(g0(1)) + 0.2);
  EXPECT_GT(std::fabs(g0(1)), 5.0);  // s1 carries a load worth measuring
  double held_worst = 0.0;
  for (int j = 0; j < kJ; ++j) held_worst = std::max(held_worst, held.deviation(j));
  std::printf("held: worst |q - q0| = %.5f rad; sag s1 %.4f rad, e1 %.4f rad (held %.5f, %.5f)\n",
              held_worst, sagging.deviation(1), sagging.deviation(3), held.deviation(1),
              held.deviation(3));
  EXPECT_LT(held_worst, 0.01);
  // Without g, s1 and e1 settle where the spring carries the load (about g / K): by far more.
  for (int j : {1, 3}) {
    EXPECT_GT(sagging.deviation(j), held.deviation(j) + 0.05) << "joint " << j;
    EXPECT_GT(sagging.deviation(j), 10.0 * held.deviation(j)) << "joint " << j;
  }
  // And down: the gripper of the sagging arm is lower than the held one.
  EXPECT_LT(sagging.sim->plant(0).gripper_position_m().z(),
            held.sim->plant(0).gripper_position_m().z() - 0.02);
}

TEST(JointPlant, APushAlongXMovesTheGripperAlongX) {
  JointDriveSimConfig c = default_joint_drive_sim_config();
  c.push.force_n = {20.0, 0.0, 0.0};
  c.push.start_s = 2.0;
  c.push.stop_s = 5.0;
  c.push.ramp_s = 0.2;
  Rig r(true, c);  // both arms on one bus (14 ids)
  // Stiffer than above so that 20 N moves the gripper a few centimetres (where the linear
  // prediction below holds), not tens.
  constexpr double kArm = 150.0, kWrist = 30.0;
  r.set_gains(kArm, 15.0, kWrist, 1.5, c);
  ASSERT_TRUE(r.start());
  // The push's clock starts when the last drive is enabled, not at the simulation's start.
  while (r.sim->enabled_at_ns() < 0 && r.clock.now < 2 * 1'000'000'000LL) r.tick();
  const std::int64_t origin_ns = r.sim->enabled_at_ns();
  ASSERT_GT(origin_ns, 0) << "not enabled within 2 s";
  const double t0 = static_cast<double>(origin_ns) * 1e-9;
  r.run_until_s(t0 + 1.95);
  std::array<Eigen::Vector3d, 2> before{r.sim->plant(0).gripper_position_m(),
                                        r.sim->plant(1).gripper_position_m()};
  EXPECT_EQ(r.sim->plant(0).push_force_n().norm(), 0.0);
  r.run_until_s(t0 + 4.5);  // pushed at full force for 2.3 s, settled
  for (int a = 0; a < hal::kArms; ++a) {
    const JointPlant& p = r.sim->plant(a);
    EXPECT_NEAR(p.push_force_n().x(), 20.0, 1e-9);
    const Eigen::Vector3d d = p.gripper_position_m() - before[static_cast<std::size_t>(a)];
    // Predicted by the joint springs: dx = J K^-1 J^T F (positive definite, so along +x).
    model::ArmPose pose;
    model::Jacobian6x7 jac;
    model::gripper_pose_and_jacobian(static_cast<model::Arm>(a), p.position_rad(),
                                     model::kGripperOffsetShortM, pose, jac);
    model::JointVector k_inv;
    for (int j = 0; j < kJ; ++j) k_inv(j) = 1.0 / (j < 4 ? kArm : kWrist);
    const Eigen::Vector3d want = jac.topRows<3>() * k_inv.asDiagonal() *
                                 jac.topRows<3>().transpose() * Eigen::Vector3d(20.0, 0.0, 0.0);
    std::printf(
        "arm %d: push moved the gripper (%.4f %.4f %.4f) m, springs predict (%.4f %.4f %.4f)\n", a,
        d.x(), d.y(), d.z(), want.x(), want.y(), want.z());
    EXPECT_GT(d.x(), 0.01) << "arm " << a;
    EXPECT_NEAR(d.x(), want.x(), 0.25 * want.x()) << "arm " << a;
  }
  r.run_until_s(t0 + 6.5);  // released at 5 s: back where it was
  for (int a = 0; a < hal::kArms; ++a) {
    const Eigen::Vector3d d =
        r.sim->plant(a).gripper_position_m() - before[static_cast<std::size_t>(a)];
    EXPECT_LT(d.norm(), 0.005) << "arm " << a;
  }
}

// Under TCG the master took up to 8 s to enable the 18 drives; a push timed from the process's
// start was then over before the arms were under control (HIL arms_can: the wheels never moved).
TEST(JointPlant, APushWaitsUntilEveryDriveIsEnabled) {
  JointDriveSimConfig c = default_joint_drive_sim_config();
  c.push.force_n = {20.0, 0.0, 0.0};
  c.push.start_s = 0.0;
  c.push.stop_s = 100.0;
  Rig r(false, c);
  ASSERT_TRUE(r.start());
  int ticks_enabling = 0;
  while (r.sim->enabled_at_ns() < 0 && r.clock.now < 5 * 1'000'000'000LL) {
    EXPECT_EQ(r.sim->plant(0).push_force_n().norm(), 0.0) << "pushed at tick " << ticks_enabling;
    r.tick();
    ++ticks_enabling;
  }
  const std::int64_t origin_ns = r.sim->enabled_at_ns();
  ASSERT_GT(origin_ns, 0);
  EXPECT_GT(ticks_enabling, 1);  // the push's start_s = 0 did not mean the simulation's t = 0
  for (int i = 0; i < r.sim->drive_count(); ++i) {
    EXPECT_EQ(r.sim->drive(i).state(), canopen::DriveState::operation_enabled) << "drive " << i;
  }
  r.run_s(0.1);
  EXPECT_NEAR(r.sim->plant(0).push_force_n().x(), 20.0, 1e-9);
  EXPECT_EQ(r.sim->enabled_at_ns(), origin_ns);  // set once
}

TEST(JointPlant, StepsDoNotAllocate) {
  JointDriveSimConfig c = default_joint_drive_sim_config();
  c.push.force_n = {0.0, 10.0, 5.0};
  c.push.start_s = 0.0;
  c.push.stop_s = 100.0;
  c.push.ramp_s = 1.0;
  Rig r(false, c);
  ASSERT_TRUE(r.start());
  r.run_s(0.2);
  long allocations = -1;
  {
    testing::CountAllocations counter;
    for (int i = 0; i < 1000; ++i) {
      r.sim->plant(0).step(1.0 + 1e-3 * i);  // the plant alone
      r.sim->plant(1).step(1.0 + 1e-3 * i);
    }
    for (int i = 0; i < 200; ++i) r.tick();  // and 1000 more plant steps inside the loop
    allocations = counter.count();
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_GT(r.sim->plant(1).push_force_n().norm(), 0.0);  // the push term was exercised
}

TEST(JointPlant, InPositionModeTheDrivesHoldThePoseAndReportTheGravityTorque) {
  Rig r(false, default_joint_drive_sim_config(), canopen::JointMode::position);
  r.compensate = false;  // CSP: the drive's position loop holds; g is not sent
  ASSERT_TRUE(r.start());
  r.run_s(1.0);
  for (int a = 0; a < hal::kArms; ++a) {
    const model::JointVector g =
        model::gravity_torque_nm(static_cast<model::Arm>(a), r.sim->plant(a).position_rad());
    for (int j = 0; j < kJ; ++j) {
      const auto jj = static_cast<std::size_t>(j);
      ASSERT_EQ(r.arms->joint_status(a, j).state, hal::DriveState::operation_enabled);
      EXPECT_LT(r.deviation(j), 1e-3) << "joint " << j;
      // 0x6077: the torque the position loop makes against gravity, to a per mille step.
      const double step_nm = 1e-3 * r.arms->units(a, j).rated_torque_nm * 100.0;
      EXPECT_NEAR(r.st[static_cast<std::size_t>(a)].effort_nm[jj], g(j), step_nm + 1e-3)
          << a << " " << j;
    }
  }
}

TEST(JointDriveSim, RefusesBusSpecsThatAreNotOneOrTwoArms) {
  RingBus a, b;
  const JointDriveSimConfig c = default_joint_drive_sim_config();
  std::string error;
  auto make = [&](const std::vector<JointBusSpec>& specs) {
    error.clear();
    return JointDriveSim::create(specs, c, error);
  };
  const std::vector<std::uint8_t> seven{1, 2, 3, 4, 5, 6, 7};
  EXPECT_FALSE(make({{&a, "vcan0", {1, 2, 3}}}));
  EXPECT_NE(error.find("--joint-bus vcan0: expected 7 node ids"), std::string::npos) << error;
  EXPECT_FALSE(make({{&a, "vcan0", seven}, {&a, "vcan0", seven}}));
  EXPECT_NE(error.find("node id 1 twice"), std::string::npos) << error;
  EXPECT_FALSE(
      make({{&a, "vcan0", {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14}}, {&b, "vcan1", seven}}));
  EXPECT_NE(error.find("two arms of 7 joints at most"), std::string::npos) << error;
  EXPECT_FALSE(make({{&a, "vcan0", {1, 2, 3, 4, 5, 6, 0}}}));
  EXPECT_NE(error.find("1..127"), std::string::npos) << error;
  JointDriveSimConfig bad = c;
  bad.push.force_n = {1.0, 0.0, 0.0};
  bad.push.start_s = 2.0;
  bad.push.stop_s = 1.0;
  error.clear();
  EXPECT_FALSE(JointDriveSim::create({{&a, "vcan0", seven}}, bad, error));
  EXPECT_NE(error.find("--push: push.stop_s"), std::string::npos) << error;
  // Same ids on two buses are two arms; the left arm starts at its nominal pose.
  auto sim = make({{&a, "vcan0", seven}, {&b, "vcan1", seven}});
  ASSERT_TRUE(sim) << error;
  EXPECT_EQ(sim->arm_count(), 2);
  EXPECT_EQ(sim->arm_of(7), 1);
  EXPECT_DOUBLE_EQ(sim->drive_position_rad(1), nominal_arm_configuration(model::Arm::left)(1));
  EXPECT_DOUBLE_EQ(sim->drive_position_rad(7), nominal_arm_configuration(model::Arm::right)(0));
}

// One process per arm bus (tandem-drive-sim --joint-arm right): the right arm alone is the right
// arm, with its own start pose and the right arm's gravity; only one arm of 7 ids may be so.
TEST(JointDriveSim, TheRightArmAloneIsTheRightArm) {
  RingBus a, b;
  JointDriveSimConfig c = default_joint_drive_sim_config();
  c.first_arm = 1;
  std::string error;
  const std::vector<std::uint8_t> seven{21, 22, 23, 24, 25, 26, 27};
  EXPECT_FALSE(JointDriveSim::create({{&a, "vcan1", seven}, {&b, "vcan2", seven}}, c, error));
  EXPECT_NE(error.find("--joint-arm right: expected one arm of 7 ids"), std::string::npos) << error;
  auto sim = JointDriveSim::create({{&a, "vcan2", seven}}, c, error);
  ASSERT_TRUE(sim) << error;
  ASSERT_EQ(sim->arm_count(), 1);
  EXPECT_EQ(sim->plant(0).config().arm, model::Arm::right);
  for (int j = 0; j < kJ; ++j) {
    EXPECT_EQ(sim->arm_of(j), 1);
    EXPECT_DOUBLE_EQ(sim->drive_position_rad(j), nominal_arm_configuration(model::Arm::right)(j));
  }
  sim->plant(0).step(0.0);
  const model::JointVector g =
      model::gravity_torque_nm(model::Arm::right, nominal_arm_configuration(model::Arm::right),
                               c.payload_kg, c.gripper_offset_m);
  for (int j = 0; j < kJ; ++j) EXPECT_NEAR(sim->plant(0).external_torque_nm()(j), -g(j), 1e-9);
}

TEST(JointPlant, PolarityMapsTheUrdfAngleAndTorqueOntoTheDrivesAxis) {
  JointDriveSimConfig c = default_joint_drive_sim_config();
  c.polarity[0][1] = -1;
  RingBus a;
  std::string error;
  auto sim = JointDriveSim::create({{&a, "vcan0", {1, 2, 3, 4, 5, 6, 7}}}, c, error);
  ASSERT_TRUE(sim) << error;
  const double q1 = nominal_arm_configuration(model::Arm::left)(1);
  EXPECT_DOUBLE_EQ(sim->drive(1).actual_position_rad(), -q1);
  EXPECT_DOUBLE_EQ(sim->drive_position_rad(1), q1);
  sim->advance_to(0);  // one plant step
  const double g1 =
      model::gravity_torque_nm(model::Arm::left, nominal_arm_configuration(model::Arm::left))(1);
  EXPECT_NEAR(sim->plant(0).external_torque_nm()(1), -g1, 1e-9);
  EXPECT_NEAR(sim->drive(1).joint_external_torque_nm(), g1, 1e-9);  // flipped onto the drive
  EXPECT_NEAR(sim->drive(3).joint_external_torque_nm(), sim->plant(0).external_torque_nm()(3),
              1e-12);
}

}  // namespace
}  // namespace tandem::sim
