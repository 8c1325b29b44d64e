// Safety monitor: how it stops. Drive drop-outs and drive faults brake all four drives
// together, failed writes are faults, stops (requested, from ready, through late ticks) and the
// acceleration check follow measured time, wheel set-points are rate-limited.
#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "safety_rig.hpp"

namespace tandem::ctrl {
namespace {

using namespace safety_test;

// A drive that was enabled and leaves operation enabled while running (it switched itself off,
// the master no longer re-enables it): a fault in that tick, and all four drives get quick_stop
// together; no set-point steps up again afterwards.
TEST(SafetyMonitor, DropOutIsAFaultAndAllDrivesBrakeTogether) {
  Rig r;
  r.cmd.wheels.velocity_radps = {2.0, 2.0, 2.0, 2.0};
  r.to_running();
  EXPECT_EQ(r.step().wheels.velocity_radps[0], 2.0);
  r.frame.base.drive[1].state = hal::DriveState::switch_on_disabled;
  const SafetyOutput& o = r.step();
  EXPECT_TRUE(r.mon.has_fault(fault::kDriveDropout));
  EXPECT_EQ(o.state, SafetyState::fault);
  EXPECT_EQ(o.wheels.request, hal::DriveRequest::quick_stop);
  r.frame.base.drive[1].state = hal::DriveState::operation_enabled;  // it comes back by itself
  for (int k = 0; k < 100; ++k) {
    const SafetyOutput& after = r.step();
    EXPECT_EQ(after.wheels.request, hal::DriveRequest::quick_stop);
    EXPECT_EQ(after.wheels.velocity_radps, (std::array<double, 4>{}));
  }
}

// A drive failing during a requested stop's ramp ends the ramp: all four brake together.
TEST(SafetyMonitor, DriveFaultDuringTheRampBrakesAllDrives) {
  Rig r;
  r.cmd.wheels.velocity_radps = {4.0, 4.0, 4.0, 4.0};
  r.to_running();
  r.mon.request_stop();
  for (int k = 0; k < 10; ++k) ASSERT_EQ(r.step().state, SafetyState::safe_stop);
  r.frame.base.drive[2].heartbeat_ok = false;
  const SafetyOutput& o = r.step();
  EXPECT_EQ(o.state, SafetyState::fault);
  EXPECT_EQ(o.wheels.request, hal::DriveRequest::quick_stop);
  EXPECT_TRUE(r.mon.has_fault(fault::kDriveHeartbeat));
}

// HAL writes that fail (a frame not sent) are a fault after the configured run of ticks; a
// write the backend refused as invalid is a fault at once. Before, they were only counted.
TEST(SafetyMonitor, WriteFailuresAndRefusedCommandsAreFaults) {
  Rig r;
  r.to_running();
  r.tick.write_failed = true;
  r.step();
  EXPECT_EQ(r.mon.state(), SafetyState::running);  // one failed tick: counted, not yet a fault
  r.tick.write_failed = false;
  r.step();
  r.tick.write_failed = true;
  r.step();
  EXPECT_EQ(r.mon.fault_count(), 0);  // not consecutive
  r.step();
  EXPECT_TRUE(r.mon.has_fault(fault::kWriteFailed));
  EXPECT_EQ(r.mon.state(), SafetyState::safe_stop);

  Rig q;
  q.to_running();
  q.tick.write_refused = true;
  q.step();
  EXPECT_TRUE(q.mon.has_fault(fault::kCommandRefused));

  SafetyConfig never;
  never.max_consecutive_write_failures = 0;
  Rig n(never);
  n.to_running();
  n.tick.write_failed = true;
  for (int k = 0; k < 100; ++k) n.step();
  EXPECT_EQ(n.mon.fault_count(), 0);
}

// A stop requested before the robot ever ran (end of a run that was never armed) completes at
// once: there is no ramp to follow, so the drives are never asked to enable.
TEST(SafetyMonitor, StopFromReadyNeverEnablesTheDrives) {
  Rig r;
  ASSERT_EQ(r.step().state, SafetyState::ready);
  r.mon.request_stop();
  for (int k = 0; k < 200; ++k) {
    const SafetyOutput& o = r.step();
    EXPECT_NE(o.wheels.request, hal::DriveRequest::enable) << k;
    EXPECT_TRUE(o.stop_complete) << k;
  }
  EXPECT_EQ(r.mon.fault_count(), 0);
}

TEST(SafetyMonitor, RequestedStopRampsThenDisablesWithoutAFault) {
  Rig r;
  r.cmd.wheels.velocity_radps = {4.0, 4.0, 4.0, 4.0};
  r.to_running();
  r.mon.request_stop();
  int ticks = 0;
  while (!r.step().stop_complete && ticks < 1000) ++ticks;
  EXPECT_EQ(ticks, 100);  // 0.5 s at 5 ms
  EXPECT_EQ(r.mon.state(), SafetyState::safe_stop);
  EXPECT_EQ(r.mon.output().wheels.request, hal::DriveRequest::disable);
  EXPECT_EQ(r.mon.fault_count(), 0);
  EXPECT_TRUE(r.mon.reset());
  EXPECT_EQ(r.step().state, SafetyState::ready);
}

// Ticks that come 15 ms apart (three periods each) during a stop: the ramp follows measured
// time, so the wheels are at zero 0.5 s after the stop began, not after 100 ticks (1.5 s).
TEST(SafetyMonitor, StopRampFollowsMeasuredTimeThroughLateTicks) {
  Rig r;
  r.cmd.wheels.velocity_radps = {4.0, 4.0, 4.0, 4.0};
  r.to_running();
  r.mon.request_stop();
  const std::int64_t t0 = r.now_ns + kDtNs;  // the tick that starts the stop
  std::int64_t t_zero = -1;
  for (int k = 0; k < 200 && t_zero < 0; ++k) {
    const SafetyOutput& o = r.step();
    if (o.wheels.velocity_radps[0] == 0.0) t_zero = r.now_ns;
    r.now_ns += 2 * kDtNs;  // two periods skipped before the next tick
  }
  ASSERT_GE(t_zero, 0);
  EXPECT_LE(t_zero - t0, 500'000'000);
  EXPECT_GT(t_zero - t0, 500'000'000 - 3 * kDtNs);
}

// The acceleration check divides by the window's measured time: 2 m/s^2 sampled by ticks 15 ms
// apart is 2 m/s^2 (inside the 3 m/s^2 limit), not 6.
TEST(SafetyMonitor, AccelerationCheckUsesMeasuredTime) {
  Rig r;
  r.to_running();
  double v = 0.0;
  for (int k = 0; k < 30; ++k) {  // up to 0.9 m/s, inside the speed limit
    r.now_ns += 2 * kDtNs;
    v += 2.0 * 3 * 0.005;
    r.est.base_twist.vx_mps = v;
    r.step();
  }
  EXPECT_FALSE(r.mon.has_fault(fault::kBaseAccel)) << v;
  EXPECT_EQ(r.mon.state(), SafetyState::running);
}

// The commanded rate: a controller that jumps from 0 to 10 rad/s gets a ramp at
// max_wheel_accel_radps2 (measured time), the same factor on every wheel, flagged as clamped.
TEST(SafetyMonitor, WheelSetPointsAreRateLimited) {
  SafetyConfig c;
  c.max_wheel_accel_radps2 = 60.0;
  Rig r(c);
  r.to_running();
  r.cmd.wheels.velocity_radps = {10.0, -10.0, 5.0, 0.0};
  const SafetyOutput& o = r.step();
  EXPECT_NEAR(o.wheels.velocity_radps[0], 60.0 * 0.005, 1e-12);
  EXPECT_NEAR(o.wheels.velocity_radps[1], -60.0 * 0.005, 1e-12);
  EXPECT_NEAR(o.wheels.velocity_radps[2], 30.0 * 0.005, 1e-12);
  EXPECT_TRUE(o.commands_clamped);
  r.now_ns += 2 * kDtNs;  // a late tick: three periods' worth
  EXPECT_NEAR(r.step().wheels.velocity_radps[0], 0.3 + 60.0 * 0.015, 1e-9);
  int ticks = 0;
  while (r.step().wheels.velocity_radps[0] < 10.0 && ticks < 100) ++ticks;
  EXPECT_EQ(ticks, 29);                     // (10 - 1.2) / 0.3 steps of 5 ms
  EXPECT_FALSE(r.step().commands_clamped);  // at the target: nothing to limit
}

}  // namespace
}  // namespace tandem::ctrl
