#pragma once
// The safety monitor tests' rig: a monitor fed a healthy frame every 5 ms (fresh stamps, drives
// enabled, heartbeats), which each test then spoils in one way. Shared by
// test_safety_monitor.cpp (checks, faults, filtering) and test_safety_monitor_stops.cpp
// (stops, drop-outs, write failures, rates, measured time).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "control/controller.hpp"
#include "control/safety_monitor.hpp"
#include "control/state_estimator.hpp"

namespace tandem::ctrl::safety_test {

inline constexpr std::int64_t kDtNs = 5'000'000;
inline const double kNaN = std::numeric_limits<double>::quiet_NaN();
inline const hal::JointArray kLeftQ0{0.35, -0.45, -0.2, 1.3, 0.1, 0.75, 0.0};
inline const hal::JointArray kRightQ0{-0.35, -0.45, 0.2, 1.3, -0.1, 0.75, 0.0};

// The set-point rate limit has its own test; the others command steps on purpose.
inline SafetyConfig no_rate_limit() {
  SafetyConfig c;
  c.max_wheel_accel_radps2 = 0.0;
  return c;
}

struct Rig {
  SafetyConfig cfg;
  SafetyMonitor mon;
  SensorFrame frame;
  StateEstimate est;
  ControlOutput cmd;
  SafetyTick tick;
  std::int64_t now_ns = 1'000'000'000;

  explicit Rig(const SafetyConfig& c = no_rate_limit()) : cfg(c), mon(c) {
    frame.arm_status = {hal::Status::ok, hal::Status::ok};
    frame.arm[0].position_rad = kLeftQ0;
    frame.arm[1].position_rad = kRightQ0;
    frame.base_status = hal::Status::ok;
    for (auto& d : frame.base.drive) {
      d.state = hal::DriveState::operation_enabled;
      d.heartbeat_ok = true;
    }
    est.arms_valid = est.odometry_valid = est.reference_set = est.filter_ready = est.valid = true;
    for (std::size_t a = 0; a < 2; ++a) {
      cmd.arm[a].position_rad = frame.arm[a].position_rad;
      cmd.arm[a].stiffness_nm_per_rad = cfg.hold_stiffness_nm_per_rad;
      cmd.arm[a].damping_nms_per_rad = cfg.hold_damping_nms_per_rad;
    }
  }
  // Fresh stamps every tick, as a healthy HAL delivers them.
  void refresh() {
    now_ns += kDtNs;
    ++tick.tick;
    frame.now_ns = now_ns;
    frame.arm[0].stamp_ns = frame.arm[1].stamp_ns = now_ns;
    frame.base.stamp_ns = now_ns;
    for (auto& d : frame.base.drive) d.last_tpdo_ns = now_ns;
  }
  const SafetyOutput& step() {
    refresh();
    return mon.step(frame, est, cmd, tick);
  }
  template <class F>
  const SafetyOutput& step_with(F mutate) {
    refresh();
    SensorFrame f = frame;
    StateEstimate e = est;
    ControlOutput c = cmd;
    SafetyTick t = tick;
    mutate(f, e, c, t);
    return mon.step(f, e, c, t);
  }
  void to_running() {
    ASSERT_EQ(step().state, SafetyState::ready);
    ASSERT_TRUE(mon.start());
    ASSERT_EQ(step().state, SafetyState::running);
  }
};

}  // namespace tandem::ctrl::safety_test
