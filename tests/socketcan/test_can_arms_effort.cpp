// The arms-on-CAN HAL's effort (CanArms::subtract_gravity over CanopenArmJoints, emulated joint
// drives on in-memory buses): the torque beyond gravity, never the gravity itself. In the cycle a
// joint enables, its TPDO1 already says operation enabled while its TPDO2 still carries the
// braked 0; taking g off that 0 reported the whole gravity load as an interaction torque and
// tripped the monitor's max_effort_nm on s1 in the HIL (arms_can) right after the enable.
#include <gtest/gtest.h>

#include <cmath>

#include "app/can_arms.hpp"
#include "canopen/arm_joints_rig.hpp"

namespace tandem::app {
namespace {

using canopen::arm_rig::impedance;
using canopen::arm_rig::Rig;

TEST(CanArmsEffort, NoGravityLoadIsReportedAsEffortThroughTheEnableAndDisable) {
  Rig r(false);
  std::string error;
  ASSERT_TRUE(r.arms->start(error)) << error;
  // What holds each arm up (as from model::gravity_torque_nm), sent in CST and taken off the
  // torque actual; the emulated joints have no gravity, so the drives' 0x6077 is this g.
  hal::JointArray g{0.0, -45.0, 3.0, 12.0, 0.5, 1.5, 0.1};
  r.arms->set_gravity_nm(0, g);
  r.arms->set_gravity_nm(1, g);
  std::array<hal::JointCommand, 2> cmd{impedance(0.0, 0, 0), impedance(0.0, 0, 0)};
  std::array<hal::JointState, 2> st{};
  int enabled_ticks = 0;
  double worst_nm = 0.0;
  auto run = [&](int ticks) {
    for (int i = 0; i < ticks; ++i) {
      r.tick(cmd, st);
      for (int a = 0; a < hal::kArms; ++a) {
        hal::JointState& s = st[static_cast<std::size_t>(a)];
        CanArms::subtract_gravity(*r.arms, a, g, s);
        for (int j = 0; j < hal::kJointsPerArm; ++j)
          worst_nm = std::max(worst_nm, std::fabs(s.effort_nm[static_cast<std::size_t>(j)]));
      }
      if (r.arms->joint_status(0, 1).state == hal::DriveState::operation_enabled) ++enabled_ticks;
    }
  };
  run(8);
  r.arms->set_request(hal::DriveRequest::enable);
  run(40);
  EXPECT_GT(enabled_ticks, 30);
  // Enabled and measured: the torque actual is g (per mille quantised: 1 per mille of the
  // rig's 0.8 N m x 100 = 0.08 N m).
  EXPECT_NEAR(st[0].effort_nm[1], 0.0, 0.1);
  EXPECT_TRUE(r.arms->torque_measured(0, 1));
  r.arms->set_request(hal::DriveRequest::disable);
  run(10);
  EXPECT_NE(r.arms->joint_status(0, 1).state, hal::DriveState::operation_enabled);
  EXPECT_LT(worst_nm, 0.1) << "a gravity load was reported as effort";
}

}  // namespace
}  // namespace tandem::app
