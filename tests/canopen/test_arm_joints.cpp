// CanopenArmJoints (the one CiA 402 master with a joint profile) against emulated joint drives
// (DriveEmulator, kind joint) on allocation-free in-memory buses: bring-up, CST and CSP cyclic
// exchange, units end to end, torque saturation, a lost / faulted / silent joint drive, and no
// allocation over many cycles.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "arm_joints_rig.hpp"
#include "emulator_rig.hpp"
#include "hal/canopen/canopen_arm_joints.hpp"
#include "hal/canopen/drive_emulator.hpp"
#include "ring_bus.hpp"
#include "support/alloc_counter.hpp"

namespace tandem::canopen {
namespace {

using namespace arm_rig;
using testing::same_pdo;

double rad_per_increment(const JointDriveUnits& u) {
  return 2.0 * std::numbers::pi / (u.increments_per_rev * u.gear_ratio);
}

TEST(ArmJoints, TorqueBringUpOnTwoBusesConfiguresModeMappingAndLimits) {
  Rig r(false);
  r.config.max_torque_per_mille[1][4] = 700;
  r.rebuild();
  std::string error;
  ASSERT_TRUE(r.arms->start(error)) << error;
  EXPECT_FALSE(r.arms->shared_bus());
  for (int a = 0; a < hal::kArms; ++a) {
    for (int j = 0; j < kJ; ++j) {
      DriveEmulator& d = r.drive(a, j);
      const ProfilePdos want = profile_pdos(DriveProfile::joint_torque, d.node_id());
      EXPECT_EQ(d.mode_of_operation(), 10);
      EXPECT_EQ(d.nmt_state(), NmtState::operational);
      EXPECT_TRUE(same_pdo(d.rpdo_config(0), want.rpdo1)) << a << " " << j;
      EXPECT_TRUE(same_pdo(d.tpdo_config(0), want.tpdo1)) << a << " " << j;
      EXPECT_TRUE(same_pdo(d.tpdo_config(1), want.tpdo2)) << a << " " << j;
      EXPECT_EQ(d.max_torque_per_mille(), a == 1 && j == 4 ? 700 : 1000);
      EXPECT_DOUBLE_EQ(r.arms->units(a, j).rated_torque_nm, 0.8);  // from 0x6076
      EXPECT_EQ(d.consumer_heartbeat(), 0x007F0032U);
    }
  }
}

TEST(ArmJoints, PositionModeOnASharedBusRemapsAndTracks) {
  Rig r(true, JointMode::position);
  std::string error;
  ASSERT_TRUE(r.arms->start(error)) << error;
  EXPECT_TRUE(r.arms->shared_bus());
  EXPECT_EQ(r.arms->master(1).config().drives, 14);
  // The emulator's default RPDO1 is the torque one: start() remapped it to cw + 0x607A.
  const PdoEntry cw_pos[] = {{0x6040, 0, 16}, {0x607A, 0, 32}};
  for (int j = 0; j < kJ; ++j) {
    EXPECT_EQ(r.drive(1, j).mode_of_operation(), 8);
    EXPECT_EQ(r.drive(1, j).rpdo_config(0).count, 2);
    EXPECT_TRUE(r.drive(1, j).rpdo_config(0).entries[1] == cw_pos[1]);
  }
  r.arms->set_request(hal::DriveRequest::enable);
  std::array<hal::JointCommand, 2> cmd{impedance(0.25, 0, 0), impedance(-0.4, 0, 0)};
  std::array<hal::JointState, 2> st{};
  // Until a drive is enabled its set-point is its own position (no jump when it is).
  for (int i = 0; i < 200; ++i) r.tick(cmd, st);
  const auto s = r.tick(cmd, st);
  EXPECT_EQ(s[0], hal::Status::ok);
  EXPECT_EQ(s[1], hal::Status::ok);
  for (int a = 0; a < hal::kArms; ++a) {
    for (int j = 0; j < kJ; ++j) {
      const double want = a == 0 ? 0.25 : -0.4;
      EXPECT_NEAR(st[static_cast<std::size_t>(a)].position_rad[static_cast<std::size_t>(j)], want,
                  1e-3)
          << a << " " << j;
      EXPECT_EQ(r.arms->joint_status(a, j).state, hal::DriveState::operation_enabled);
    }
  }
}

TEST(ArmJoints, TorqueImpedanceConvergesWithGravityOffsetAndUnitsEndToEnd) {
  Rig r(false);
  r.config.units[0][2].polarity = -1;  // a drive counting against the URDF axis
  r.rebuild();
  std::string error;
  ASSERT_TRUE(r.arms->start(error)) << error;
  r.arms->set_request(hal::DriveRequest::enable);
  hal::JointArray g{};
  g[3] = 5.0;  // Nm: the steady state moves by g / K
  r.arms->set_gravity_nm(1, g);
  std::array<hal::JointCommand, 2> cmd{impedance(0.3, 50, 5), impedance(0.3, 50, 5)};
  std::array<hal::JointState, 2> st{};
  for (int i = 0; i < 600; ++i) r.tick(cmd, st);
  r.tick(cmd, st);
  for (int a = 0; a < hal::kArms; ++a) {
    for (int j = 0; j < kJ; ++j) {
      const auto aa = static_cast<std::size_t>(a);
      const auto jj = static_cast<std::size_t>(j);
      const double want = 0.3 + (a == 1 && j == 3 ? 0.1 : 0.0);
      EXPECT_NEAR(st[aa].position_rad[jj], want, 5e-3) << a << " " << j;
      // End to end: what read() reports is the drive's own state in the URDF's frame.
      const JointDriveUnits& u = r.arms->units(a, j);
      const DriveEmulator& d = r.drive(a, j);
      EXPECT_NEAR(st[aa].position_rad[jj], u.polarity * d.actual_position_rad(),
                  rad_per_increment(u))
          << a << " " << j;
      EXPECT_NEAR(st[aa].effort_nm[jj], u.polarity * d.torque_actual_per_mille() * 1e-3 * 0.8 * 100,
                  1e-9);
    }
  }
  // The polarity -1 joint really turned the other way in the drive's own count.
  EXPECT_LT(r.drive(0, 2).actual_position_rad(), -0.29);
  // The emulated joint has no gravity: the commanded g is balanced by the spring alone, so the
  // joint sits g / K away and the drive's torque (0x6077) is back to ~0.
  EXPECT_NEAR(st[1].effort_nm[3], 0.0, 0.1);
  EXPECT_GT(r.drive(1, 3).actual_position_rad(), 0.39);
  EXPECT_EQ(r.arms->counters().torque_saturations, 0U);
}

TEST(ArmJoints, TorqueIsSaturatedAtTheDrivesMaxTorque) {
  Rig r(false);
  r.config.max_torque_per_mille[0][1] = 100;  // 100 per mille of 0.8 Nm x 100 = 8 Nm
  r.rebuild();
  std::string error;
  ASSERT_TRUE(r.arms->start(error)) << error;
  r.arms->set_request(hal::DriveRequest::enable);
  std::array<hal::JointCommand, 2> cmd{impedance(0.0, 0, 0), impedance(0.0, 0, 0)};
  std::array<hal::JointState, 2> st{};
  for (int i = 0; i < 10; ++i) r.tick(cmd, st);
  ASSERT_EQ(r.arms->joint_status(0, 1).state, hal::DriveState::operation_enabled);
  cmd[0] = impedance(-1.0, 100, 0);  // 100 Nm asked
  r.tick(cmd, st);
  r.tick(cmd, st);
  EXPECT_EQ(r.drive(0, 1).target_torque_per_mille(), -100);
  EXPECT_EQ(r.drive(0, 0).target_torque_per_mille(), -1000);  // the others at their 1000
  EXPECT_EQ(r.drive(0, 1).max_torque_per_mille(), 100);
  EXPECT_GE(r.arms->counters().torque_saturations, 2U * kJ);
  // A non-finite set-point: that joint gets no torque and write() says so.
  cmd[0].position_rad[5] = std::nan("");
  r.arms->read(0, st[0]);
  EXPECT_EQ(r.arms->write(0, cmd[0]), hal::Status::invalid_arg);
  r.clock.sleep_until_ns(r.clock.now + 5 * kMs);
  EXPECT_EQ(r.drive(0, 5).target_torque_per_mille(), 0);
}

TEST(ArmJoints, ADriveRefusingTheMaxTorqueStopsStartUpNamingIt) {
  Rig r(false);
  r.config.max_torque_per_mille[0][2] = 40000;  // the emulator takes 1..32767
  r.rebuild();
  std::string error;
  EXPECT_FALSE(r.arms->start(error));
  EXPECT_NE(error.find("CANopen node 13 (left arm joint 2)"), std::string::npos) << error;
  EXPECT_NE(error.find("max torque (object 0x6072:0x00) = 40000"), std::string::npos) << error;
  EXPECT_NE(error.find("abort code 0x06090030"), std::string::npos) << error;
}

TEST(ArmJoints, LostFaultedAndSilentJointDrivesAreReportedAsForTheWheels) {
  Rig r(false);
  std::string error;
  ASSERT_TRUE(r.arms->start(error)) << error;
  r.arms->set_request(hal::DriveRequest::enable);
  std::array<hal::JointCommand, 2> cmd{impedance(0.1, 30, 3), impedance(0.1, 30, 3)};
  std::array<hal::JointState, 2> st{};
  for (int i = 0; i < 40; ++i) r.tick(cmd, st);
  auto s = r.tick(cmd, st);
  ASSERT_EQ(s[0], hal::Status::ok);
  ASSERT_EQ(s[1], hal::Status::ok);
  // EMCY: arm 0 joint 5 faults.
  r.drive(0, 5).inject_fault(kEmcyOverCurrent, kErrRegCurrent);
  for (int i = 0; i < 4; ++i) s = r.tick(cmd, st);
  EXPECT_TRUE(r.arms->joint_status(0, 5).emcy_pending);
  EXPECT_EQ(r.arms->joint_status(0, 5).emcy_code, kEmcyOverCurrent);
  EXPECT_FALSE(r.arms->joint_status(0, 4).emcy_pending);
  // Silent TPDO1 (heartbeats still come): arm 1 joint 0 goes stale, nobody else.
  r.drop_id = kCobTpdo1 + r.node(1, 0);
  for (int i = 0; i < 4; ++i) s = r.tick(cmd, st);
  EXPECT_EQ(s[1], hal::Status::stale);
  EXPECT_TRUE(r.arms->joint_status(1, 0).heartbeat_ok);
  r.drop_id = 0;
  for (int i = 0; i < 2; ++i) s = r.tick(cmd, st);
  EXPECT_EQ(s[1], hal::Status::ok);
  // Lost: arm 1 joint 3 stops answering; its heartbeat is late after 35 ms.
  r.drive(1, 3).kill();
  for (int i = 0; i < 10; ++i) s = r.tick(cmd, st);
  EXPECT_EQ(s[1], hal::Status::failed);
  EXPECT_FALSE(r.arms->joint_status(1, 3).heartbeat_ok);
  EXPECT_TRUE(r.arms->joint_status(1, 2).heartbeat_ok);
  EXPECT_NE(s[0], hal::Status::failed);  // the other arm's bus does not care
}

// In the cycle a drive enables, its TPDO1 says operation enabled while its TPDO2 still carries
// the torque actual from before (0: braked); the effort is taken only from a TPDO2 sampled since
// the change, and the same when the drive drops out of operation enabled (its last TPDO2 still
// holds the load it carried).
TEST(ArmJoints, EffortIsOnlyATorqueActualSampledSinceTheLastEnableOrDisable) {
  Rig r(false);
  std::string error;
  ASSERT_TRUE(r.arms->start(error)) << error;
  hal::JointArray g{};
  g[1] = 40.0;  // N m added to arm 0's s1 command: its drive carries that once enabled
  r.arms->set_gravity_nm(0, g);
  std::array<hal::JointCommand, 2> cmd{impedance(0.0, 0, 0), impedance(0.0, 0, 0)};
  std::array<hal::JointState, 2> st{};
  for (int i = 0; i < 8; ++i) r.tick(cmd, st);  // disabled: measured zeros
  EXPECT_TRUE(r.arms->torque_measured(0, 1));
  r.arms->set_request(hal::DriveRequest::enable);
  int enabled_ticks = 0, unmeasured_enabled = 0, measured_enabled = 0;
  for (int i = 0; i < 40; ++i) {
    r.tick(cmd, st);
    const bool on = r.arms->joint_status(0, 1).state == hal::DriveState::operation_enabled;
    const bool measured = r.arms->torque_measured(0, 1);
    if (!on) continue;
    if (++enabled_ticks == 1) {
      EXPECT_FALSE(measured) << "the enabling cycle's TPDO2 is old";
    }
    if (!measured) {
      ++unmeasured_enabled;
      EXPECT_EQ(st[0].effort_nm[1], 0.0);
    } else {
      ++measured_enabled;
      EXPECT_NEAR(st[0].effort_nm[1], 40.0, 0.1) << "tick " << i;  // the drive's 0x6077
    }
  }
  EXPECT_GT(enabled_ticks, 30);
  EXPECT_EQ(unmeasured_enabled, 1);  // one cycle late, not more
  EXPECT_GT(measured_enabled, 30);
  // Dropping out (disable): the first TPDO2 after the change still says 40 N m.
  r.arms->set_request(hal::DriveRequest::disable);
  bool seen_off = false;
  for (int i = 0; i < 10; ++i) {
    r.tick(cmd, st);
    const bool on = r.arms->joint_status(0, 1).state == hal::DriveState::operation_enabled;
    if (on) continue;
    if (!seen_off) {
      EXPECT_FALSE(r.arms->torque_measured(0, 1));
    }
    seen_off = true;
    EXPECT_LT(std::fabs(st[0].effort_nm[1]), 1.0) << "tick " << i;
  }
  EXPECT_TRUE(seen_off);
  EXPECT_TRUE(r.arms->torque_measured(0, 1));
}

// A joint whose TPDO2 stops (its TPDO1 still comes) while it enables: no torque actual since the
// enable, so its effort is no measurement; once that has lasted the TPDO1 stale time the arm is
// stale, as for a missing TPDO1.
TEST(ArmJoints, AJointWithoutATorqueActualSinceItsEnableGoesStale) {
  Rig r(false);
  std::string error;
  ASSERT_TRUE(r.arms->start(error)) << error;
  std::array<hal::JointCommand, 2> cmd{impedance(0.0, 10, 1), impedance(0.0, 10, 1)};
  std::array<hal::JointState, 2> st{};
  for (int i = 0; i < 4; ++i) r.tick(cmd, st);
  r.drop_id = kCobTpdo2 + r.node(1, 6);
  r.arms->set_request(hal::DriveRequest::enable);
  std::array<hal::Status, 2> s{};
  for (int i = 0; i < 20; ++i) s = r.tick(cmd, st);
  EXPECT_EQ(r.arms->joint_status(1, 6).state, hal::DriveState::operation_enabled);
  EXPECT_FALSE(r.arms->torque_measured(1, 6));
  EXPECT_EQ(st[1].effort_nm[6], 0.0);
  EXPECT_EQ(s[1], hal::Status::stale);
  EXPECT_EQ(s[0], hal::Status::ok);
  r.drop_id = 0;
  for (int i = 0; i < 2; ++i) s = r.tick(cmd, st);
  EXPECT_TRUE(r.arms->torque_measured(1, 6));
  EXPECT_EQ(s[1], hal::Status::ok);
}

TEST(ArmJoints, CyclicReadWriteDoesNotAllocate) {
  for (const bool shared : {false, true}) {
    Rig r(shared);
    std::string error;
    ASSERT_TRUE(r.arms->start(error)) << error;
    r.arms->set_request(hal::DriveRequest::enable);
    std::array<hal::JointCommand, 2> cmd{impedance(0.2, 40, 4), impedance(-0.2, 40, 4)};
    std::array<hal::JointState, 2> st{};
    for (int i = 0; i < 20; ++i) r.tick(cmd, st);
    hal::JointArray g{};
    long allocations = 0;
    {
      tandem::testing::CountAllocations counter;
      for (int i = 0; i < 3000; ++i) {
        g[0] = 0.001 * (i % 100);
        r.arms->set_gravity_nm(0, g);
        if (i == 1500) r.arms->set_request(hal::DriveRequest::quick_stop);
        if (i == 2000) r.arms->set_request(hal::DriveRequest::enable);
        r.tick(cmd, st);
      }
      allocations = counter.count();
    }
    EXPECT_EQ(allocations, 0) << (shared ? "shared bus" : "two buses");
    EXPECT_GT(r.arms->master(0).counters().tpdo1, 3000U * kJ);
    // What a tick of the arms costs here (both arms' read() + write(), 14 drives; no bound
    // asserted: the machine is shared).
    std::vector<double> us;
    us.reserve(1000);
    for (int i = 0; i < 1000; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      for (int a = 0; a < hal::kArms; ++a) r.arms->read(a, st[static_cast<std::size_t>(a)]);
      for (int a = 0; a < hal::kArms; ++a) r.arms->write(a, cmd[static_cast<std::size_t>(a)]);
      const auto t1 = std::chrono::steady_clock::now();
      us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      r.clock.sleep_until_ns(r.clock.now + 5 * kMs);
    }
    std::sort(us.begin(), us.end());
    std::printf("arms read()+write(), 14 joint drives, %s: median %.2f us, p99 %.2f us\n",
                shared ? "one bus" : "two buses", us[500], us[990]);
  }
}

}  // namespace
}  // namespace tandem::canopen
