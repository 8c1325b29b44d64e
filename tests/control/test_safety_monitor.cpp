#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>

#include "control/controller.hpp"
#include "control/safety_monitor.hpp"
#include "control/state_estimator.hpp"
#include "model/mecanum.hpp"
#include "safety_rig.hpp"
#include "support/alloc_counter.hpp"

namespace tandem::ctrl {
namespace {

using namespace safety_test;

TEST(SafetyMonitor, ConfigValidationNamesTheField) {
  SafetyConfig c;
  EXPECT_EQ(validate(c), nullptr);
  c.safe_stop_ramp_s = 0.0;
  EXPECT_NE(std::string(validate(c)).find("safe_stop_ramp_s"), std::string::npos);
  c = SafetyConfig{};
  c.accel_window_ticks = 64;
  EXPECT_NE(std::string(validate(c)).find("accel_window_ticks"), std::string::npos);
  c = SafetyConfig{};
  c.joint_position_margin_rad = 5.0;
  EXPECT_NE(std::string(validate(c)).find("joint_lower_rad"), std::string::npos);
  c = SafetyConfig{};
  c.hold_stiffness_nm_per_rad[0] = 1e6;
  EXPECT_NE(std::string(validate(c)).find("hold_stiffness_nm_per_rad"), std::string::npos);
}

TEST(SafetyMonitor, InitReadyRunningAndCommandsPass) {
  Rig r;
  EXPECT_EQ(r.mon.state(), SafetyState::init);
  EXPECT_FALSE(r.mon.start());  // not ready yet
  r.cmd.wheels.velocity_radps = {1.0, -2.0, 3.0, -4.0};
  const SafetyOutput& o = r.step();
  EXPECT_EQ(o.state, SafetyState::ready);
  EXPECT_EQ(o.wheels.velocity_radps, (std::array<double, 4>{}));  // not running: no motion
  EXPECT_EQ(o.wheels.request, hal::DriveRequest::disable);
  ASSERT_TRUE(r.mon.start());
  const SafetyOutput& o2 = r.step();
  EXPECT_EQ(o2.state, SafetyState::running);
  EXPECT_EQ(o2.wheels.velocity_radps, r.cmd.wheels.velocity_radps);
  EXPECT_EQ(o2.wheels.request, hal::DriveRequest::enable);
  EXPECT_EQ(o2.arm[0].position_rad, kLeftQ0);
  EXPECT_FALSE(o2.commands_clamped);
  EXPECT_EQ(r.mon.fault_count(), 0);
  EXPECT_FALSE(r.mon.reset());  // nothing to reset while running
}

TEST(SafetyMonitor, AvailabilityProblemsHoldInitBackWithoutLatching) {
  Rig r;
  auto stale = [](SensorFrame& f, StateEstimate&, ControlOutput&, SafetyTick&) {
    f.arm[1].stamp_ns -= 50'000'000;
  };
  auto no_heartbeat = [](SensorFrame& f, StateEstimate&, ControlOutput&, SafetyTick&) {
    f.base.drive[2].heartbeat_ok = false;
  };
  EXPECT_EQ(r.step_with(stale).state, SafetyState::init);
  EXPECT_EQ(r.step_with(no_heartbeat).state, SafetyState::init);
  EXPECT_EQ(r.step().state, SafetyState::ready);
  EXPECT_EQ(r.step_with(no_heartbeat).state, SafetyState::init);  // ready falls back to init
  EXPECT_EQ(r.mon.fault_count(), 0);
  // A value problem is a fault even in init, and nothing is moving, so drives just stay off.
  const SafetyOutput& o = r.step_with([](SensorFrame& f, StateEstimate&, ControlOutput&,
                                         SafetyTick&) { f.arm[0].effort_nm[1] = 1e3; });
  EXPECT_EQ(o.state, SafetyState::fault);
  EXPECT_EQ(o.wheels.request, hal::DriveRequest::disable);
  EXPECT_TRUE(r.mon.has_fault(fault::kArmEffort));
}

void healthy_joint_drives(SensorFrame& f) {
  for (hal::JointState& a : f.arm) {
    a.drives_reported = true;
    for (hal::DriveStatus& d : a.drive) {
      d.state = hal::DriveState::operation_enabled;
      d.heartbeat_ok = true;
    }
  }
}

struct FaultCase {
  const char* expected;
  int index;
  void (*mutate)(SensorFrame&, StateEstimate&, ControlOutput&, SafetyTick&);
};

const FaultCase kCases[] = {
    {fault::kNonFiniteInput, 3,
     [](SensorFrame& f, StateEstimate&, ControlOutput&, SafetyTick&) {
       f.arm[0].position_rad[3] = std::nan("");
     }},
    {fault::kNonFiniteInput, 8,
     [](SensorFrame& f, StateEstimate&, ControlOutput&, SafetyTick&) {
       f.arm[1].effort_nm[1] = std::nan("");
     }},
    {fault::kNonFiniteInput, kWheelIndexBase + 2,
     [](SensorFrame& f, StateEstimate&, ControlOutput&, SafetyTick&) {
       f.base.velocity_radps[2] = std::nan("");
     }},
    {fault::kJointPosition, 10,
     [](SensorFrame& f, StateEstimate&, ControlOutput&, SafetyTick&) {
       f.arm[1].position_rad[3] = 2.61;
     }},
    {fault::kJointVelocity, 5,
     [](SensorFrame& f, StateEstimate&, ControlOutput&, SafetyTick&) {
       f.arm[0].velocity_radps[5] = -4.5;
     }},
    {fault::kArmEffort, 7,
     [](SensorFrame& f, StateEstimate&, ControlOutput&, SafetyTick&) {
       f.arm[1].effort_nm[0] = 30.0;
     }},
    {fault::kGripperDisplacement, 1,
     [](SensorFrame&, StateEstimate& e, ControlOutput&, SafetyTick&) {
       e.gripper_displacement_m[1] = {0.2, 0.2, 0.1};
     }},
    // One gripper 2 cm further along the table than at the start, the other where it was: the
    // rigid table's grip span changed by 2 cm (limit 1 cm), though each arm is well inside its
    // displacement limit.
    {fault::kGripSpan, -1,
     [](SensorFrame&, StateEstimate& e, ControlOutput&, SafetyTick&) {
       e.gripper_position_m[0] = {0.7, 0.25, 0.1};
       e.gripper_position_m[1] = {0.7, -0.25, 0.1};
       e.gripper_displacement_m[0] = {0.0, 0.02, 0.0};
       e.gripper_displacement_m[1] = {0.0, 0.0, 0.0};
     }},
    // Arm joints that are CiA 402 drives (on CAN): a joint's own fault and EMCY, named by joint.
    {fault::kDriveEmcy, 9,
     [](SensorFrame& f, StateEstimate&, ControlOutput&, SafetyTick&) {
       healthy_joint_drives(f);
       f.arm[1].drive[2].emcy_pending = true;
       f.arm[1].drive[2].emcy_code = 0x2310;
     }},
    {fault::kDriveFault, 3,
     [](SensorFrame& f, StateEstimate&, ControlOutput&, SafetyTick&) {
       healthy_joint_drives(f);
       f.arm[0].drive[3].state = hal::DriveState::fault;
     }},
    {fault::kDriveHeartbeat, 13,
     [](SensorFrame& f, StateEstimate&, ControlOutput&, SafetyTick&) {
       healthy_joint_drives(f);
       f.arm[1].drive[6].heartbeat_ok = false;
     }},
    {fault::kBaseSpeed, 0,
     [](SensorFrame&, StateEstimate& e, ControlOutput&, SafetyTick&) {
       e.base_twist.vy_mps = 1.3;
     }},
    {fault::kBaseSpeed, 2,
     [](SensorFrame&, StateEstimate& e, ControlOutput&, SafetyTick&) {
       e.base_twist.wz_radps = -1.6;
     }},
    {fault::kJointStale, 7,
     [](SensorFrame& f, StateEstimate&, ControlOutput&, SafetyTick&) {
       f.arm_status[1] = hal::Status::stale;
     }},
    {fault::kJointStale, 0,
     [](SensorFrame& f, StateEstimate&, ControlOutput&, SafetyTick&) {
       f.arm[0].stamp_ns -= 25'000'000;
     }},
    {fault::kArmRead, 0,
     [](SensorFrame& f, StateEstimate&, ControlOutput&, SafetyTick&) {
       f.arm_status[0] = hal::Status::failed;
     }},
    {fault::kBaseStale, -1,
     [](SensorFrame& f, StateEstimate&, ControlOutput&, SafetyTick&) {
       f.base.stamp_ns -= 25'000'000;
     }},
    {fault::kBaseRead, -1,
     [](SensorFrame& f, StateEstimate&, ControlOutput&, SafetyTick&) {
       f.base_status = hal::Status::failed;
     }},
    {fault::kTpdoStale, kWheelIndexBase + 3,
     [](SensorFrame& f, StateEstimate&, ControlOutput&, SafetyTick&) {
       f.base.drive[3].last_tpdo_ns -= 25'000'000;
     }},
    {fault::kDriveFault, kWheelIndexBase + 1,
     [](SensorFrame& f, StateEstimate&, ControlOutput&, SafetyTick&) {
       f.base.drive[1].state = hal::DriveState::fault;
     }},
    {fault::kDriveHeartbeat, kWheelIndexBase + 0,
     [](SensorFrame& f, StateEstimate&, ControlOutput&, SafetyTick&) {
       f.base.drive[0].heartbeat_ok = false;
     }},
    {fault::kDriveEmcy, kWheelIndexBase + 2,
     [](SensorFrame& f, StateEstimate&, ControlOutput&, SafetyTick&) {
       f.base.drive[2].emcy_pending = true;
       f.base.drive[2].emcy_code = 0x2310;
     }},
    {fault::kEstimate, -1,
     [](SensorFrame&, StateEstimate& e, ControlOutput&, SafetyTick&) {
       e.sample[4] = std::nanf("");
     }},
    {fault::kEstimate, 0,
     [](SensorFrame&, StateEstimate& e, ControlOutput&, SafetyTick&) { e.sample[0] = 3.0f; }},
    {fault::kEstimate, 1,
     [](SensorFrame&, StateEstimate& e, ControlOutput&, SafetyTick&) { e.sample[5] = -40.0f; }},
    {fault::kOverrun, -1,
     [](SensorFrame&, StateEstimate&, ControlOutput&, SafetyTick& t) { t.overrun = true; }},
    {fault::kNonFiniteCommand, -1,
     [](SensorFrame&, StateEstimate&, ControlOutput& c, SafetyTick&) {
       c.wheels.velocity_radps[1] = std::nan("");
     }},
    {fault::kNonFiniteCommand, -1,
     [](SensorFrame&, StateEstimate&, ControlOutput& c, SafetyTick&) {
       c.arm[1].stiffness_nm_per_rad[6] = std::nan("");
     }},
};

// Every check, one tick of its condition while running: the named fault is raised with this
// tick, the monitor stops, the fault stays latched after the condition is gone, and only an
// explicit reset() clears it.
TEST(SafetyMonitor, EachCheckRaisesItsFaultWhichLatchesUntilReset) {
  for (const FaultCase& fc : kCases) {
    Rig r;
    r.to_running();
    const SafetyOutput& o = r.step_with(fc.mutate);
    const std::uint64_t raised_at = r.tick.tick;
    // A wheel drive's own fault brakes all four at once (quick stop); every other fault ramps,
    // a joint drive's too (the wheels are sound, and the arms hold).
    const std::string name = fc.expected;
    const bool drive_level = (name == fault::kTpdoStale || name == fault::kDriveFault ||
                              name == fault::kDriveHeartbeat || name == fault::kDriveEmcy) &&
                             fc.index >= kWheelIndexBase;
    EXPECT_EQ(o.state, drive_level ? SafetyState::fault : SafetyState::safe_stop) << fc.expected;
    if (drive_level) {
      EXPECT_EQ(o.wheels.request, hal::DriveRequest::quick_stop) << fc.expected;
    }
    ASSERT_TRUE(r.mon.has_fault(fc.expected)) << fc.expected;
    EXPECT_GE(o.new_faults, 1) << fc.expected;
    bool found = false;
    for (int i = 0; i < r.mon.fault_count(); ++i) {
      const FaultRecord& rec = r.mon.fault_at(i);
      if (std::string(rec.name) == fc.expected && rec.index == fc.index) {
        found = true;
        EXPECT_EQ(rec.tick, raised_at) << fc.expected;
      }
    }
    EXPECT_TRUE(found) << fc.expected << " index " << fc.index;
    if (!drive_level) {
      EXPECT_FALSE(r.mon.reset()) << fc.expected;  // not while the ramp runs
    }
    for (int k = 0; k < 200; ++k) r.step();  // condition gone
    EXPECT_EQ(r.mon.state(), SafetyState::fault) << fc.expected;
    EXPECT_TRUE(r.mon.has_fault(fc.expected)) << fc.expected;
    ASSERT_TRUE(r.mon.reset()) << fc.expected;
    EXPECT_EQ(r.mon.fault_count(), 0);
    EXPECT_EQ(r.mon.state(), SafetyState::init);
    EXPECT_EQ(r.step().state, SafetyState::ready) << fc.expected;
  }
}

TEST(SafetyMonitor, BaseAccelerationUsesAFiniteDifferenceWindow) {
  Rig r;
  r.to_running();
  // 1 m/s^2 is inside the 3 m/s^2 limit.
  for (int k = 0; k < 100; ++k) {
    r.est.base_twist.vx_mps = 0.005 * k;
    r.step();
  }
  EXPECT_EQ(r.mon.state(), SafetyState::running);
  r.est.base_twist.vx_mps += 0.3;  // 0.3 m/s in one tick: 6 m/s^2 over the 10-tick window
  r.step();
  EXPECT_TRUE(r.mon.has_fault(fault::kBaseAccel));
  EXPECT_EQ(r.mon.state(), SafetyState::safe_stop);
}

// Constant base-frame speed while turning is still an acceleration in the world (v * wz).
TEST(SafetyMonitor, BaseAccelerationIncludesTheTurn) {
  Rig r;
  r.est.base_twist = model::BaseTwist{1.0, 0.0, 1.4};  // v * wz = 1.4 m/s^2: fine
  r.to_running();
  for (int k = 0; k < 50; ++k) {
    r.est.base_pose.yaw_rad += 1.4 * 0.005;
    r.step();
  }
  EXPECT_EQ(r.mon.fault_count(), 0);
  SafetyConfig c;
  c.max_base_accel_mps2 = 1.0;
  Rig tight(c);
  tight.est.base_twist = r.est.base_twist;
  tight.to_running();
  for (int k = 0; k < 50; ++k) {
    tight.est.base_pose.yaw_rad += 1.4 * 0.005;
    tight.step();
  }
  EXPECT_TRUE(tight.mon.has_fault(fault::kBaseAccel));
}

TEST(SafetyMonitor, DrivesGetAGracePeriodToEnableThenItIsAFault) {
  Rig r;
  for (auto& d : r.frame.base.drive) d.state = hal::DriveState::switch_on_disabled;
  r.cmd.wheels.velocity_radps = {2.0, 2.0, 2.0, 2.0};
  r.to_running();
  for (int k = 0; k < 50; ++k) {
    const SafetyOutput& o = r.step();
    EXPECT_EQ(o.wheels.request, hal::DriveRequest::enable);
    EXPECT_EQ(o.wheels.velocity_radps[0], 0.0);  // no set-point before enabled
  }
  // Three drives enable, the fourth never does: a fault once the grace has run out.
  for (int w = 0; w < 3; ++w)
    r.frame.base.drive[static_cast<std::size_t>(w)].state = hal::DriveState::operation_enabled;
  for (int k = 51; k < r.cfg.drive_enable_grace_ticks; ++k) {  // to_running() ran one
    EXPECT_EQ(r.step().wheels.velocity_radps[0], 0.0);  // still no set-point: not all enabled
  }
  EXPECT_EQ(r.mon.state(), SafetyState::running);
  r.step();
  EXPECT_TRUE(r.mon.has_fault(fault::kDriveNotEnabled));
  EXPECT_FALSE(r.mon.has_fault(fault::kDriveDropout));
}

TEST(SafetyMonitor, PredictionAndOverrunFaultsCountConsecutiveTicks) {
  SafetyConfig c;
  c.max_prediction_invalid_ticks = 3;
  c.max_consecutive_overruns = 2;
  Rig r(c);
  r.to_running();
  r.tick.prediction_ok = false;
  r.step();
  r.step();
  r.tick.prediction_ok = true;
  r.step();  // run broken
  r.tick.overrun = true;
  r.step();
  r.tick.overrun = false;
  r.step();
  EXPECT_EQ(r.mon.state(), SafetyState::running);
  r.tick.prediction_ok = false;
  for (int k = 0; k < 3; ++k) r.step();
  EXPECT_TRUE(r.mon.has_fault(fault::kPrediction));
  EXPECT_FALSE(r.mon.has_fault(fault::kOverrun));
  // Default: prediction problems are the controller's business (fallback), never a fault.
  Rig d;
  d.to_running();
  d.tick.prediction_ok = false;
  for (int k = 0; k < 500; ++k) d.step();
  EXPECT_EQ(d.mon.fault_count(), 0);
}

void check_ramp(double ramp_s) {
  SafetyConfig c;
  c.safe_stop_ramp_s = ramp_s;
  Rig r(c);
  r.cmd.wheels.velocity_radps = {10.0, -10.0, 5.0, 0.0};
  r.to_running();
  const std::array<double, 4> v0 = r.cmd.wheels.velocity_radps;
  const hal::JointArray q_at_stop = r.frame.arm[0].position_rad;
  r.frame.arm[0].effort_nm[2] = 100.0;  // raise a fault
  const std::int64_t t_stop = r.now_ns + kDtNs;
  double prev = 10.0;
  std::int64_t t_zero = -1;
  for (int k = 0; k < 1000 && t_zero < 0; ++k) {
    const SafetyOutput& o = r.step();
    r.frame.arm[0].effort_nm[2] = 0.0;
    r.frame.arm[0].position_rad[1] += 0.001;  // the arm sags: the hold must not follow it
    ASSERT_EQ(o.state, SafetyState::safe_stop);
    EXPECT_EQ(o.arm[0].position_rad, q_at_stop);
    EXPECT_EQ(o.wheels.request, hal::DriveRequest::enable);
    const double mag = std::fabs(o.wheels.velocity_radps[0]);
    EXPECT_LE(mag, prev);
    prev = mag;
    // Straight line from v0: every wheel keeps the same fraction, so the base keeps its heading.
    const double frac = o.wheels.velocity_radps[0] / v0[0];
    EXPECT_NEAR(o.wheels.velocity_radps[2], v0[2] * frac, 1e-12);
    if (mag == 0.0) t_zero = r.now_ns;
  }
  ASSERT_GE(t_zero, 0);
  EXPECT_LE(static_cast<double>(t_zero - t_stop) * 1e-9, ramp_s + 1e-9);
  const SafetyOutput& after = r.step();
  EXPECT_EQ(after.state, SafetyState::fault);
  EXPECT_EQ(after.wheels.request, hal::DriveRequest::quick_stop);
  EXPECT_TRUE(after.stop_complete);
  EXPECT_EQ(after.wheels.velocity_radps, (std::array<double, 4>{}));
  EXPECT_EQ(after.arm[0].position_rad, q_at_stop);
  for (int k = 0; k < 10; ++k) EXPECT_EQ(r.step().wheels.request, hal::DriveRequest::quick_stop);
}

TEST(SafetyMonitor, SafeStopRampsToZeroWithinTheConfiguredTimeThenQuickStops) {
  check_ramp(0.5);
  check_ramp(0.2);
  check_ramp(0.0125);  // shorter than 3 ticks
}

TEST(SafetyMonitor, FiltersCommandsByClamping) {
  Rig r;
  r.to_running();
  r.cmd.wheels.velocity_radps = {30.0, 15.0, -30.0, 0.0};
  r.cmd.arm[1].position_rad[3] = 10.0;
  r.cmd.arm[0].stiffness_nm_per_rad[0] = 1e4;
  const SafetyOutput& o = r.step();
  EXPECT_EQ(o.state, SafetyState::running);
  EXPECT_TRUE(o.commands_clamped);
  EXPECT_DOUBLE_EQ(o.wheels.velocity_radps[0], 15.0);
  EXPECT_DOUBLE_EQ(o.wheels.velocity_radps[1], 7.5);
  EXPECT_DOUBLE_EQ(o.wheels.velocity_radps[2], -15.0);
  EXPECT_DOUBLE_EQ(o.arm[1].position_rad[3],
                   r.cfg.joint_upper_rad[3] - r.cfg.joint_position_margin_rad);
  EXPECT_DOUBLE_EQ(o.arm[0].stiffness_nm_per_rad[0], r.cfg.max_stiffness_nm_per_rad);
}

TEST(SafetyMonitor, ResetAfterADriveFaultRequestsFaultResetInInit) {
  Rig r;
  r.to_running();
  r.frame.base.drive[1].state = hal::DriveState::fault;
  for (int k = 0; k < 150; ++k) r.step();
  ASSERT_EQ(r.mon.state(), SafetyState::fault);
  ASSERT_TRUE(r.mon.reset());
  const SafetyOutput& o = r.step();  // drive still in fault: blocked in init, not re-latched
  EXPECT_EQ(o.state, SafetyState::init);
  EXPECT_EQ(o.wheels.request, hal::DriveRequest::fault_reset);
  EXPECT_EQ(r.mon.fault_count(), 0);
  r.frame.base.drive[1].state = hal::DriveState::switch_on_disabled;
  EXPECT_EQ(r.step().state, SafetyState::ready);
}

TEST(SafetyMonitor, FaultListIsFixedSizeAndDeduplicated) {
  Rig r;
  r.mon.raise(fault::kOverrun, 7);
  r.mon.raise(fault::kOverrun, 8);
  EXPECT_EQ(r.mon.fault_count(), 1);
  EXPECT_EQ(r.mon.fault_at(0).tick, 7u);
  for (int i = 0; i < 40; ++i) r.mon.raise(fault::kArmEffort, 9, i);
  EXPECT_EQ(r.mon.fault_count(), kMaxFaults);
  EXPECT_EQ(r.mon.faults_dropped(), 41u - kMaxFaults);
  EXPECT_EQ(r.step().state, SafetyState::fault);  // an external raise() stops like any other
}

// The whole per-tick chain (estimator -> controller -> monitor) allocates nothing.
TEST(SafetyMonitor, NoHeapAllocationInATick) {
  StateEstimatorConfig sc;
  StateEstimator se(sc);
  ControllerConfig cc;
  cc.mode = ControlMode::intent;
  Controller ctl(cc);
  SafetyMonitor mon{SafetyConfig{}};
  Rig r;  // for the frame contents
  est::Prediction pred{};
  for (auto& row : pred) row = est::Sample{0.1f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
  int running_ticks = 0;
  tandem::testing::CountAllocations counter;
  for (int k = 0; k < 10'000; ++k) {
    r.refresh();
    r.frame.arm[0].position_rad[0] = kLeftQ0[0] + 0.02 * std::sin(0.01 * k);
    r.frame.base.velocity_radps = {0.5, 0.5, 0.5, 0.5};
    if (k == 5000) r.frame.arm[1].position_rad[2] = kNaN;  // a fault path too
    const StateEstimate& e = se.update(r.frame);
    const ControlOutput& c = ctl.step(e, pred, e.valid ? est::kHorizon : 0);
    SafetyTick t;
    t.tick = r.tick.tick;
    t.prediction_ok = prediction_finite(pred, est::kHorizon);
    const SafetyOutput& o = mon.step(r.frame, e, c, t);
    if (o.state == SafetyState::ready) mon.start();
    if (o.state == SafetyState::running) ++running_ticks;
  }
  tandem::testing::count_allocations_on_this_thread(false);
  EXPECT_EQ(counter.count(), 0);
  EXPECT_GT(running_ticks, 4000);  // the loop really ran the controller path
  EXPECT_EQ(mon.state(), SafetyState::fault);
}

// max_grip_span_change_m = 0 turns the rigid-table check off (a bench whose arms hold no table);
// the same 2 cm change latches with the default 1 cm limit.
TEST(SafetyMonitor, GripSpanCheckOffAtZero) {
  auto spread = [](SensorFrame&, StateEstimate& e, ControlOutput&, SafetyTick&) {
    e.gripper_position_m[0] = {0.7, 0.25, 0.1};
    e.gripper_position_m[1] = {0.7, -0.25, 0.1};
    e.gripper_displacement_m[0] = {0.0, 0.02, 0.0};
    e.gripper_displacement_m[1] = {0.0, 0.0, 0.0};
  };
  SafetyConfig off = no_rate_limit();
  off.max_grip_span_change_m = 0.0;
  ASSERT_EQ(validate(off), nullptr);
  Rig a(off);
  a.to_running();
  EXPECT_EQ(a.step_with(spread).state, SafetyState::running);
  EXPECT_FALSE(a.mon.has_fault(fault::kGripSpan));
  EXPECT_NEAR(a.mon.max_grip_span_change_seen_m(), 0.02, 1e-9);  // still measured
  Rig b;
  b.to_running();
  b.step_with(spread);
  EXPECT_TRUE(b.mon.has_fault(fault::kGripSpan));
  off.max_grip_span_change_m = -0.01;
  EXPECT_NE(validate(off), nullptr);
}

}  // namespace
}  // namespace tandem::ctrl
