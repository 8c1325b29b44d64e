#pragma once
// The arms' joints on in-memory buses, shared by tests/canopen/test_arm_joints.cpp and the app's
// CanArms effort test: CanopenArmJoints (one or two buses) against 14 emulated joint drives
// (DriveEmulator, kind joint), pumped on every sleep of a manual clock, one 5 ms tick as the loop
// does it (read both arms, write both arms, sleep).
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "canopen/fake_bus.hpp"
#include "canopen/ring_bus.hpp"
#include "hal/canopen/canopen_arm_joints.hpp"
#include "hal/canopen/drive_emulator.hpp"

namespace tandem::canopen::arm_rig {

using testing::ManualClock;
using testing::RingBus;
constexpr std::int64_t kMs = 1'000'000;
constexpr int kJ = hal::kJointsPerArm;

struct BusRig {
  RingBus master_side;  // the master's end: its sends go to to_drives, it reads its own ring
  RingBus to_drives;
  RingBus drive_side;  // the drives' end: their sends go to from_drives
  RingBus from_drives;
  std::vector<std::unique_ptr<DriveEmulator>> drives;
  BusRig() {
    master_side.peer = &to_drives;
    drive_side.peer = &from_drives;
  }
};

inline DriveParams joint_params() {
  DriveParams p;
  p.kind = DriveKind::joint;
  p.joint_units.rated_torque_nm = 0.8;  // not the config's 0.5: start() must read 0x6076
  return p;
}

struct Rig {
  std::unique_ptr<BusRig> bus[2];
  bool shared;
  ManualClock clock;
  std::uint32_t drop_id = 0;  // frames from the drives with this id never reach the master
  ArmJointsConfig config;
  std::unique_ptr<CanopenArmJoints> arms;

  explicit Rig(bool shared_bus, JointMode mode = JointMode::torque,
               const DriveParams& p = joint_params())
      : shared(shared_bus) {
    bus[0] = std::make_unique<BusRig>();
    bus[1] = std::make_unique<BusRig>();
    config.mode = mode;
    for (int a = 0; a < hal::kArms; ++a) {
      BusRig& b = *bus[shared ? 0 : a];
      for (int j = 0; j < kJ; ++j)
        b.drives.push_back(std::make_unique<DriveEmulator>(node(a, j), b.drive_side, p));
    }
    clock.on_sleep = [this](std::int64_t now) { pump(now); };
    pump(0);
    arms = std::make_unique<CanopenArmJoints>(
        bus[0]->master_side, shared ? nullptr : &bus[1]->master_side, clock, config);
  }
  std::uint8_t node(int arm, int joint) const {
    return config.node_ids[static_cast<std::size_t>(arm)][static_cast<std::size_t>(joint)];
  }
  DriveEmulator& drive(int arm, int joint) {
    return *bus[shared ? 0 : arm]
                ->drives[static_cast<std::size_t>((shared ? arm * kJ : 0) + joint)];
  }
  void pump(std::int64_t now) {
    for (auto& b : bus) {
      hal::CanFrame f;
      while (b->to_drives.receive(f)) {
        for (auto& d : b->drives) d->on_frame(f, now);
      }
      for (auto& d : b->drives) d->advance_to(now);
      while (b->from_drives.receive(f)) {
        if (f.id != drop_id) b->master_side.push(f);
      }
    }
  }
  void rebuild() {
    arms = std::make_unique<CanopenArmJoints>(
        bus[0]->master_side, shared ? nullptr : &bus[1]->master_side, clock, config);
  }
  // One 5 ms tick as the loop does it: read both arms, write both arms, sleep.
  std::array<hal::Status, 2> tick(const std::array<hal::JointCommand, 2>& cmd,
                                  std::array<hal::JointState, 2>& state) {
    std::array<hal::Status, 2> s{};
    for (int a = 0; a < hal::kArms; ++a)
      s[static_cast<std::size_t>(a)] = arms->read(a, state[static_cast<std::size_t>(a)]);
    for (int a = 0; a < hal::kArms; ++a) arms->write(a, cmd[static_cast<std::size_t>(a)]);
    clock.sleep_until_ns(clock.now + 5 * kMs);
    return s;
  }
};

inline hal::JointCommand impedance(double q_set, double k, double d) {
  hal::JointCommand c;
  c.position_rad.fill(q_set);
  c.stiffness_nm_per_rad.fill(k);
  c.damping_nms_per_rad.fill(d);
  return c;
}

}  // namespace tandem::canopen::arm_rig
