#pragma once
// Both arms' joint drives (JointDriveSim, what tandem-drive-sim runs) under the firmware's joint
// master (CanopenArmJoints, torque mode) over allocation-free in-memory buses, pumped on every
// sleep of a manual clock; a tick is the loop's: read, the firmware's gravity, write. Shared by
// tests/sim/test_joint_plant.cpp and tests/app/test_drive_side_world.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "canopen/fake_bus.hpp"
#include "canopen/ring_bus.hpp"
#include "hal/canopen/canopen_arm_joints.hpp"
#include "hal/sim/joint_plant.hpp"
#include "hal/sim/sim_world.hpp"
#include "model/baxter_dynamics.hpp"

namespace tandem::sim::joint_rig {

using canopen::testing::ManualClock;
using canopen::testing::RingBus;
constexpr std::int64_t kMs = 1'000'000;
constexpr int kJ = hal::kJointsPerArm;

// Both arms on two buses (left: nodes 11..17, right: 21..27, the firmware's defaults), or both
// on one bus with 14 ids.
struct Rig {
  struct Bus {
    RingBus master_side, to_drives, drive_side, from_drives;
    Bus() {
      master_side.peer = &to_drives;
      drive_side.peer = &from_drives;
    }
  };
  std::unique_ptr<Bus> bus[2];
  bool shared;
  ManualClock clock;
  canopen::ArmJointsConfig config;
  std::unique_ptr<JointDriveSim> sim;
  std::unique_ptr<canopen::CanopenArmJoints> arms;
  bool compensate = true;  // the firmware's g: model gravity at the measured q, every tick
  std::array<hal::JointCommand, 2> cmd{};
  std::array<hal::JointState, 2> st{};

  explicit Rig(bool shared_bus, const JointDriveSimConfig& c = default_joint_drive_sim_config(),
               canopen::JointMode mode = canopen::JointMode::torque)
      : shared(shared_bus) {
    config.mode = mode;
    bus[0] = std::make_unique<Bus>();
    bus[1] = std::make_unique<Bus>();
    std::vector<JointBusSpec> specs;
    auto ids = [&](int a) {
      std::vector<std::uint8_t> v;
      for (std::uint8_t n : config.node_ids[static_cast<std::size_t>(a)]) v.push_back(n);
      return v;
    };
    if (shared) {
      std::vector<std::uint8_t> both = ids(0);
      for (std::uint8_t n : ids(1)) both.push_back(n);
      specs.push_back({&bus[0]->drive_side, "mem0", both});
    } else {
      specs.push_back({&bus[0]->drive_side, "mem0", ids(0)});
      specs.push_back({&bus[1]->drive_side, "mem1", ids(1)});
    }
    std::string error;
    sim = JointDriveSim::create(specs, c, error);
    EXPECT_TRUE(sim) << error;
    clock.on_sleep = [this](std::int64_t now) { pump(now); };
    pump(0);
    arms = std::make_unique<canopen::CanopenArmJoints>(
        bus[0]->master_side, shared ? nullptr : &bus[1]->master_side, clock, config);
    // Moderate impedance (the wrists' lighter links get a lighter spring).
    set_gains(30.0, 3.0, 10.0, 0.5, c);
  }
  // K, D of s0..e1 and of w0..w2; set-point = the start pose.
  void set_gains(double k_arm, double d_arm, double k_wrist, double d_wrist,
                 const JointDriveSimConfig& c) {
    for (int a = 0; a < hal::kArms; ++a) {
      hal::JointCommand& k = cmd[static_cast<std::size_t>(a)];
      const model::JointVector q0 = c.initial_q[static_cast<std::size_t>(a)];
      for (int j = 0; j < kJ; ++j) {
        const auto jj = static_cast<std::size_t>(j);
        k.position_rad[jj] = q0(j);
        k.stiffness_nm_per_rad[jj] = j < 4 ? k_arm : k_wrist;
        k.damping_nms_per_rad[jj] = j < 4 ? d_arm : d_wrist;
      }
    }
  }
  void pump(std::int64_t now) {
    for (auto& b : bus) {
      hal::CanFrame f;
      while (b->to_drives.receive(f)) sim->on_frame(b->drive_side, f, now);
    }
    sim->advance_to(now);
    for (auto& b : bus) {
      hal::CanFrame f;
      while (b->from_drives.receive(f)) b->master_side.push(f);
    }
  }
  bool start() {
    std::string error;
    const bool ok = arms->start(error);
    EXPECT_TRUE(ok) << error;
    arms->set_request(hal::DriveRequest::enable);
    return ok;
  }
  // One 5 ms tick as the loop does it: read, the firmware's gravity from the reading, write.
  void tick() {
    for (int a = 0; a < hal::kArms; ++a) {
      const auto aa = static_cast<std::size_t>(a);
      arms->read(a, st[aa]);
      hal::JointArray g{};
      if (compensate) {
        const model::JointVector gv = model::gravity_torque_nm(
            static_cast<model::Arm>(a), model::to_joint_vector(st[aa].position_rad));
        for (int j = 0; j < kJ; ++j) g[static_cast<std::size_t>(j)] = gv(j);
      }
      arms->set_gravity_nm(a, g);
    }
    for (int a = 0; a < hal::kArms; ++a) arms->write(a, cmd[static_cast<std::size_t>(a)]);
    clock.sleep_until_ns(clock.now + 5 * kMs);
  }
  void run_s(double s) {
    const int n = static_cast<int>(std::lround(s / 0.005));
    for (int i = 0; i < n; ++i) tick();
  }
  // Until the simulation's own time (from the drives' power-on; the push counts from when
  // every drive was enabled, JointDriveSim::enabled_at_ns).
  void run_until_s(double t_s) {
    while (static_cast<double>(clock.now) * 1e-9 < t_s) tick();
  }
  // Largest |q - q0| of joint j over both arms (URDF, the plant's reading).
  double deviation(int j) const {
    double worst = 0.0;
    for (int a = 0; a < hal::kArms; ++a) {
      const model::JointVector q0 = nominal_arm_configuration(static_cast<model::Arm>(a));
      worst = std::max(worst, std::fabs(sim->plant(a).position_rad()(j) - q0(j)));
    }
    return worst;
  }
};

}  // namespace tandem::sim::joint_rig
