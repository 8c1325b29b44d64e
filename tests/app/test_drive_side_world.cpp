// The table and the human on the drive side (app/sim/drive_sim_world.hpp, what
// `tandem-drive-sim --world TASK` runs): the world of the lockstep simulator coupled to the 14
// emulated joint drives through their external torque, seen by the firmware's joint master
// only through CAN frames (in-memory buses here, vcan in the HIL). The base is held still (no
// wheels), so what the human does reaches the robot through the arms alone.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string>

#include "app/sim/drive_sim_world.hpp"
#include "model/baxter_kinematics.hpp"
#include "sim/joint_plant_rig.hpp"
#include "support/alloc_counter.hpp"

namespace tandem::drive_sim {
namespace {

using sim::joint_rig::Rig;
constexpr std::array<const canopen::DriveEmulator*, model::kMecanumWheels> kNoWheels{};

// The rig's firmware-side reading of arm a's gripper (URDF base frame), from the CAN master's
// joint positions: what the firmware's estimator sees.
Eigen::Vector3d firmware_gripper_m(const Rig& r, int a) {
  return model::gripper_pose(static_cast<model::Arm>(a),
                             model::to_joint_vector(r.st[static_cast<std::size_t>(a)].position_rad),
                             model::kGripperOffsetShortM)
      .position_m;
}

// start_when_enabled() at every 5 ms pass of the rig, as tandem-drive-sim's loop calls it, until
// the settled world attaches; how many passes that took (-1: not within 5 s).
int start_world(Rig& r, DriveSideWorld& world, std::string& error) {
  for (int pass = 1; pass <= 1000; ++pass) {
    if (world.start_when_enabled(r.clock.now, error)) return pass;
    if (!error.empty()) return -1;
    r.run_s(0.005);
  }
  return -1;
}

WorldArgs forward_task(double lead_in_s) {
  WorldArgs w;
  w.task = "forward";
  w.seed = 1;
  w.lead_in_s = lead_in_s;
  return w;
}

TEST(DriveSideWorld, WaitsForEnabledDrivesThenHoldsTheTableAndTheHumanPullsTheArmsForward) {
  Rig r(false);  // both arms, one bus each (the firmware's layout)
  r.set_gains(30.0, 3.0, 8.0, 0.8, sim::default_joint_drive_sim_config());  // config/*.yaml's hold
  DriveSideWorld world(forward_task(2.0), *r.sim, kNoWheels);
  std::string error;
  EXPECT_FALSE(world.start_when_enabled(r.clock.now, error));  // drives not enabled yet
  EXPECT_FALSE(world.started());
  ASSERT_TRUE(r.start());
  r.run_s(0.5);
  // Settled in slices (2 s at 0.5 ms steps, 10 steps a pass) while the drives keep running.
  const int passes = start_world(r, world, error);
  EXPECT_EQ(passes, 400) << error;
  EXPECT_TRUE(world.started());
  EXPECT_FALSE(world.start_when_enabled(r.clock.now, error));  // once
  const std::array<Eigen::Vector3d, 2> held{firmware_gripper_m(r, 0), firmware_gripper_m(r, 1)};

  // Lead-in: the human holds the start; the arms take the table's weight through their drives
  // (half of 10 kg: ~25 N per gripper) and sag under it by their compliance at these gains
  // (measured 1.3 cm back, 5.6 cm down), then settle: 2.5 mm in the last 0.8 s, the human's hold
  // spring taking over some of the weight; not dropping or ringing.
  r.run_s(1.0);
  const std::array<Eigen::Vector3d, 2> settled{firmware_gripper_m(r, 0), firmware_gripper_m(r, 1)};
  r.run_s(0.8);
  const double span0 = (held[0] - held[1]).norm();
  for (int a = 0; a < 2; ++a) {
    const auto aa = static_cast<std::size_t>(a);
    const Eigen::Vector3d d = firmware_gripper_m(r, a) - held[aa];
    std::printf("lead-in arm %d: gripper moved (%.4f, %.4f, %.4f) m under the table\n", a, d.x(),
                d.y(), d.z());
    EXPECT_LT(d.z(), -0.01) << "arm " << a;  // the weight is on the arms
    EXPECT_LT(d.norm(), 0.08) << "arm " << a;
    EXPECT_LT((firmware_gripper_m(r, a) - settled[aa]).norm(), 0.005) << "arm " << a;  // 2.5 mm
  }
  EXPECT_NEAR((firmware_gripper_m(r, 0) - firmware_gripper_m(r, 1)).norm(), span0, 0.005);

  // The plan runs: the human walks forward; the base cannot follow, so the table pulls both
  // grippers forward (+x) against the arms' impedance until the human's pull is at its cap.
  r.run_s(3.0);
  for (int a = 0; a < 2; ++a) {
    const Eigen::Vector3d d = firmware_gripper_m(r, a) - held[static_cast<std::size_t>(a)];
    std::printf("walking arm %d: gripper moved (%.4f, %.4f, %.4f) m\n", a, d.x(), d.y(), d.z());
    EXPECT_GT(d.x(), 0.03) << "arm " << a;
    EXPECT_GT(d.x(), 3.0 * std::fabs(d.y())) << "arm " << a;
  }
  // The grippers move together: the table between them is rigid.
  EXPECT_NEAR((firmware_gripper_m(r, 0) - firmware_gripper_m(r, 1)).norm(), span0, 0.01);
  EXPECT_FALSE(world.done());
}

TEST(DriveSideWorld, RefusesAnUnknownTaskAndOneArm) {
  WorldArgs w = forward_task(1.0);
  w.task = "sideways";
  const std::string e = validate(w);
  EXPECT_NE(e.find("--world sideways: expected a task (lateral_left"), std::string::npos) << e;
  EXPECT_EQ(validate(forward_task(1.0)), "");
  w = forward_task(-1.0);
  EXPECT_NE(validate(w).find("--world-lead-in"), std::string::npos);

  sim::JointDriveSimConfig c = sim::default_joint_drive_sim_config();
  c.first_arm = 1;
  canopen::testing::RingBus bus;
  std::string error;
  auto one = sim::JointDriveSim::create({{&bus, "mem0", {21, 22, 23, 24, 25, 26, 27}}}, c, error);
  ASSERT_TRUE(one) << error;
  DriveSideWorld world(forward_task(0.0), *one, kNoWheels);
  // Its drives are not enabled, so it does not try; attaching directly says why it cannot.
  EXPECT_FALSE(one->attach_world(&world, error));
  EXPECT_NE(error.find("needs both arms in one process"), std::string::npos) << error;
}

TEST(DriveSideWorld, AdvancingTheWorldDoesNotAllocate) {
  Rig r(false);
  DriveSideWorld world(forward_task(0.5), *r.sim, kNoWheels);
  ASSERT_TRUE(r.start());
  r.run_s(0.2);
  std::string error;
  ASSERT_GT(start_world(r, world, error), 0) << error;
  r.run_s(0.5);
  long allocations = -1;
  {
    testing::CountAllocations counter;
    r.run_s(2.0);  // lead-in and walking: 400 plant and world steps
    allocations = counter.count();
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_TRUE(world.started());
}

}  // namespace
}  // namespace tandem::drive_sim
