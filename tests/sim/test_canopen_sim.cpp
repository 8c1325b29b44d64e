// End-to-end: CanopenWheelBase + four DriveEmulators on the SimCanBus, all on one SimClock.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <memory>
#include <string>

#include "canopen_world.hpp"
#include "control/safety_monitor.hpp"

namespace tandem::sim {
namespace {

using namespace canopen_world;  // NOLINT: the shared test world
using canopen::CanopenWheelBase;
using canopen::MasterConfig;
using hal::DriveRequest;
using hal::DriveState;

TEST(CanopenSim, StartConfiguresEveryDrive) {
  World w;
  w.start();
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(w.drive(i).nmt_state(), canopen::NmtState::operational);
    EXPECT_EQ(w.drive(i).mode_of_operation(), 9);
    EXPECT_EQ(w.drive(i).producer_heartbeat_ms(), 10);
    EXPECT_EQ(w.drive(i).consumer_heartbeat(), 0x007F0032U);
    EXPECT_EQ(w.drive(i).state(), DriveState::switch_on_disabled);
  }
  // Start-up takes a few hundred ms, not seconds: ~50 SDO transfers per drive (PDO mapping
  // included), each at least one 1 ms poll of the SDO client here.
  EXPECT_LT(w.clock.now_ns(), 600 * kMs);
}

TEST(CanopenSim, DrivesEnableAndFollowCommandedVelocities) {
  canopen::DriveParams dp;
  dp.time_constant_s = 0.05;
  dp.max_accel_radps2 = 500.0;
  World w({}, dp);
  w.start();
  const std::array<double, 4> v = {1.0, -2.0, 3.0, -4.0};
  int ticks_to_enable = -1;
  for (int k = 0; k < 20 && ticks_to_enable < 0; ++k) {
    w.tick(command(DriveRequest::enable, v));
    bool all = true;
    for (const auto& d : w.state.drive) all = all && d.state == DriveState::operation_enabled;
    if (all) ticks_to_enable = k + 1;
  }
  ASSERT_GT(ticks_to_enable, 0);
  EXPECT_LE(ticks_to_enable, 6);  // 0x06, 0x07, 0x0F, one cycle each, plus bus latency
  // First-order lag: after 3 time constants about 95 % of the target, after 1 s all of it.
  w.run(command(DriveRequest::enable, v), 30);  // 150 ms
  for (int i = 0; i < 4; ++i) {
    const double ratio =
        w.state.velocity_radps[static_cast<std::size_t>(i)] / v[static_cast<std::size_t>(i)];
    EXPECT_GT(ratio, 0.85) << i;
    EXPECT_LT(ratio, 0.97) << i;
  }
  w.run(command(DriveRequest::enable, v), 170);
  EXPECT_EQ(w.last_read, hal::Status::ok);
  EXPECT_EQ(w.last_write, hal::Status::ok);
  for (int i = 0; i < 4; ++i) {
    const auto u = static_cast<std::size_t>(i);
    EXPECT_NEAR(w.state.velocity_radps[u], v[u], 1e-3);
    EXPECT_NEAR(w.drive(i).actual_velocity_radps(), v[u], 1e-3);
    EXPECT_NEAR(w.state.position_rad[u], w.drive(i).actual_position_rad(), 0.05 * std::fabs(v[u]));
    EXPECT_TRUE(w.state.drive[u].heartbeat_ok);
    EXPECT_FALSE(w.state.drive[u].emcy_pending);
    EXPECT_LE(w.state.stamp_ns - w.state.drive[u].last_tpdo_ns, kTick);
  }
  EXPECT_EQ(w.base->counters().malformed, 0U);
  EXPECT_EQ(w.base->counters().unknown, 0U);
  EXPECT_EQ(w.base->counters().late_writes, 0U);
  w.run({}, 3, false);  // the loop skips three ticks
  w.tick(command(DriveRequest::enable, v));
  EXPECT_EQ(w.base->counters().late_writes, 1U);
}

TEST(CanopenSim, PolarityFlipsTheDriveNotTheApi) {
  MasterConfig mc;
  mc.polarity = {1, -1, 1, -1};
  World w(mc);
  w.start();
  w.run(command(DriveRequest::enable, {1, 1, 1, 1}), 200);
  EXPECT_NEAR(w.drive(1).actual_velocity_radps(), -1.0, 1e-3);
  EXPECT_NEAR(w.state.velocity_radps[1], 1.0, 1e-3);
  EXPECT_NEAR(w.drive(0).actual_velocity_radps(), 1.0, 1e-3);
}

TEST(CanopenSim, KilledDriveIsDetectedByHeartbeatTimeout) {
  World w;
  w.start();
  const auto cmd = command(DriveRequest::enable, {1, 1, 1, 1});
  w.run(cmd, 40);
  ASSERT_EQ(w.last_read, hal::Status::ok);
  w.drive(2).kill();
  const std::int64_t killed_at = w.clock.now_ns();
  std::int64_t detected_at = -1;
  for (int k = 0; k < 40 && detected_at < 0; ++k) {
    w.tick(cmd);
    if (!w.state.drive[2].heartbeat_ok) detected_at = w.clock.now_ns();
  }
  ASSERT_GT(detected_at, 0);
  // Late by more than the master's timeout (35 ms), detected within one more tick of it.
  EXPECT_GE(detected_at - killed_at, 35 * kMs - 10 * kMs);
  EXPECT_LE(detected_at - killed_at, 35 * kMs + 2 * kTick);
  EXPECT_EQ(w.last_read, hal::Status::failed);
  EXPECT_GT(w.clock.now_ns() - w.state.drive[2].last_tpdo_ns, w.base->config().tpdo_stale_ns);
  // The base reading is stamped with its oldest wheel's data, so the monitor's base age sees it.
  EXPECT_EQ(w.state.stamp_ns, w.state.drive[2].last_tpdo_ns);
  for (int i : {0, 1, 3}) EXPECT_TRUE(w.state.drive[static_cast<std::size_t>(i)].heartbeat_ok);
}

// max_base_age_ms on the CANopen backend: a drive whose TPDOs stop (heartbeat still going)
// ages the base reading, so the safety monitor's base age check fires on it. Before,
// the reading was stamped with the read time and the check could never fire here.
TEST(CanopenSim, SilentPdosAgeTheBaseReading) {
  World w;
  w.start();
  const auto cmd = command(DriveRequest::enable, {1, 1, 1, 1});
  w.run(cmd, 40);
  ASSERT_EQ(w.last_read, hal::Status::ok);
  EXPECT_GE(w.state.stamp_ns, w.clock.now_ns() - 2 * kTick);  // fresh: within the last SYNCs
  w.bus.set_drop({{0x182, 0x182}, 1, 0.0});                   // every TPDO1 of node 2 is lost
  w.run(cmd, 10);
  const std::int64_t age = w.clock.now_ns() - w.state.stamp_ns;
  EXPECT_GE(age, 8 * kTick);
  // What the monitor's base age check computes (now - stamp) is past its default limit.
  EXPECT_GT(age, ctrl::SafetyConfig{}.max_base_age_ns);
}

TEST(CanopenSim, InjectedFaultShowsUpAndIsResetWithConfirmation) {
  World w;
  w.start();
  w.run(command(DriveRequest::enable, {2, 2, 2, 2}), 100);
  w.drive(1).inject_fault(canopen::kEmcyOverCurrent, canopen::kErrRegCurrent);
  w.run(command(DriveRequest::enable, {2, 2, 2, 2}), 30);
  const auto& s = w.state.drive[1];
  EXPECT_EQ(s.state, DriveState::fault);
  EXPECT_TRUE(s.emcy_pending);
  EXPECT_EQ(s.emcy_code, canopen::kEmcyOverCurrent);
  EXPECT_NE(s.error_register & canopen::kErrRegCurrent, 0);
  EXPECT_NEAR(w.drive(1).actual_velocity_radps(), 0.0, 0.05);  // fault reaction stopped it
  EXPECT_EQ(w.state.drive[0].state, DriveState::operation_enabled);
  EXPECT_EQ(w.base->counters().emcys, 1U);
  // Enable does not clear a fault; fault_reset does, with confirmation.
  w.run(command(DriveRequest::fault_reset), 10);
  EXPECT_TRUE(w.base->power_state_machine(1).fault_reset_confirmed());
  EXPECT_EQ(w.state.drive[1].state, DriveState::switch_on_disabled);
  EXPECT_FALSE(w.state.drive[1].emcy_pending);  // the drive sent EMCY 0x0000 (error reset)
  w.run(command(DriveRequest::enable, {2, 2, 2, 2}), 100);
  EXPECT_EQ(w.state.drive[1].state, DriveState::operation_enabled);
  EXPECT_NEAR(w.state.velocity_radps[1], 2.0, 1e-2);
}

TEST(CanopenSim, DeadMasterStopsDrivesThroughTheirConsumerHeartbeat) {
  World w;
  w.start();
  w.run(command(DriveRequest::enable, {3, 3, 3, 3}), 200);
  for (int i = 0; i < 4; ++i) ASSERT_NEAR(w.drive(i).actual_velocity_radps(), 3.0, 1e-3);
  // The controller hangs: no more write(), so no RPDO, SYNC or heartbeat.
  w.run({}, 10, false);  // 50 ms = the drives' consumer time
  w.run({}, 30, false);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(w.drive(i).state(), DriveState::fault) << i;
    EXPECT_EQ(w.drive(i).last_emcy_code(), canopen::kEmcyHeartbeat);
    EXPECT_NEAR(w.drive(i).actual_velocity_radps(), 0.0, 0.02);
    EXPECT_EQ(w.drive(i).counters().heartbeat_timeouts, 1U);
  }
  EXPECT_EQ(w.state.drive[0].emcy_code, canopen::kEmcyHeartbeat);  // the master saw the EMCY
}

// A flood of frames on the master's bus: one read() takes at most max_rx_frames_per_read of
// them (a tick's work stays bounded), counts that it stopped there, and the rest is read over
// the following ticks; nothing is lost.
TEST(CanopenSim, ReadTakesABoundedNumberOfFramesPerTick) {
  SimCanBusConfig bc;
  bc.tx_capacity = 512;
  bc.rx_capacity = 1024;
  World w({}, {}, bc);
  w.start();
  const auto cmd = command(DriveRequest::enable, {1, 1, 1, 1});
  w.run(cmd, 20);
  ASSERT_EQ(w.base->counters().rx_budget_hits, 0U);  // the drives alone never reach it
  hal::CanFrame lss;
  lss.id = 0x7E5;  // not consumed by the master: counted as unknown
  lss.len = 8;
  for (int i = 0; i < 300; ++i) ASSERT_EQ(w.spare_ep->send(lss), hal::SendResult::sent);
  const auto before = w.base->counters();
  w.clock.sleep_until_ns(w.clock.now_ns() + kMs);  // all 300 delivered to the master's queue
  w.t = w.clock.now_ns();
  w.tick(cmd);
  const auto one = w.base->counters();
  EXPECT_LE(one.rx_frames - before.rx_frames, 64U);
  EXPECT_EQ(one.rx_budget_hits, 1U);
  for (int k = 0; k < 10; ++k) w.tick(cmd);
  EXPECT_EQ(w.base->counters().unknown - before.unknown, 300U);
}

TEST(CanopenSim, MalformedAndUnknownFramesAreCountedAndIgnored) {
  World w;
  w.start();
  const auto cmd = command(DriveRequest::enable, {1, 1, 1, 1});
  w.run(cmd, 50);
  const auto before = w.base->counters();
  hal::CanFrame bad_tpdo;
  bad_tpdo.id = 0x181;
  bad_tpdo.len = 2;
  bad_tpdo.data[0] = 0x08;  // would read as "fault" if decoded
  hal::CanFrame bad_hb;
  bad_hb.id = 0x702;
  bad_hb.len = 3;
  hal::CanFrame bad_emcy;
  bad_emcy.id = 0x083;
  bad_emcy.len = 5;
  hal::CanFrame lss;
  lss.id = 0x7E5;
  lss.len = 8;
  hal::CanFrame other_node;
  other_node.id = 0x18A;  // TPDO of a node that is not ours
  other_node.len = 6;
  for (const auto& f : {bad_tpdo, bad_hb, bad_emcy, lss, other_node}) w.spare_ep->send(f);
  w.run(cmd, 2);
  const auto after = w.base->counters();
  EXPECT_EQ(after.malformed - before.malformed, 3U);
  EXPECT_EQ(after.unknown - before.unknown, 2U);
  EXPECT_EQ(w.last_read, hal::Status::ok);
  for (const auto& d : w.state.drive) EXPECT_EQ(d.state, DriveState::operation_enabled);
}

TEST(CanopenSim, NonFiniteCommandIsRejectedAndSentAsZero) {
  World w;
  w.start();
  w.run(command(DriveRequest::enable, {1, 1, 1, 1}), 100);
  w.tick(command(DriveRequest::enable, {1, NAN, 1, 1}));
  EXPECT_EQ(w.last_write, hal::Status::invalid_arg);
  w.run(command(DriveRequest::enable, {1, INFINITY, 1, 1}), 100);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(w.drive(i).actual_velocity_radps(), 0.0, 1e-3);
  w.tick(command(DriveRequest::enable, {1000, 0, 0, 0}));
  EXPECT_EQ(w.last_write, hal::Status::invalid_arg);  // clamped to max_velocity_radps
}

TEST(CanopenSim, QuickStopFromAnotherPathStopsAllDrives) {
  World w;
  w.start();
  w.run(command(DriveRequest::enable, {4, 4, 4, 4}), 200);
  CanopenWheelBase::send_quick_stop_all(*w.spare_ep, w.base->config());
  w.run({}, 1, false);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(w.drive(i).state(), DriveState::quick_stop_active);
  w.run({}, 12, false);  // 4 rad/s at the default 80 rad/s^2 ramp: 50 ms
  for (int i = 0; i < 4; ++i) {
    // Quick stop ends in switch on disabled; the loop is silent here, so the consumer
    // heartbeat (50 ms) may already have turned that into a fault. Either way: stopped.
    const DriveState s = w.drive(i).state();
    EXPECT_TRUE(s == DriveState::switch_on_disabled || s == DriveState::fault) << i;
    EXPECT_NEAR(w.drive(i).actual_velocity_radps(), 0.0, 0.02);
  }
  CanopenWheelBase::send_nmt_stop_all(*w.spare_ep);
  w.run({}, 1, false);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(w.drive(i).nmt_state(), canopen::NmtState::stopped);
}

TEST(CanopenSim, StartFailsReadablyWithoutBootUp) {
  World w;
  w.drive(2).kill();
  std::string err;
  EXPECT_FALSE(w.base->start(err));
  EXPECT_NE(err.find("node 3 (wheel 2)"), std::string::npos) << err;
  EXPECT_NE(err.find("boot-up"), std::string::npos) << err;
  EXPECT_NE(err.find("0x703"), std::string::npos) << err;
}

TEST(CanopenSim, StartRejectsANonCia402Device) {
  canopen::DriveParams dp;
  dp.device_type = 0x00000191;  // CiA 401 I/O module
  World w({}, dp);
  std::string err;
  EXPECT_FALSE(w.base->start(err));
  EXPECT_NE(err.find("0x1000"), std::string::npos) << err;
  EXPECT_NE(err.find("node 1"), std::string::npos) << err;
}

TEST(CanopenSim, StartRejectsBadConfigNamingTheField) {
  MasterConfig mc;
  mc.node_ids = {1, 2, 2, 4};
  World w(mc);
  std::string err;
  EXPECT_FALSE(w.base->start(err));
  EXPECT_NE(err.find("MasterConfig.node_ids[2]"), std::string::npos) << err;
}

TEST(CanopenSim, RebootedDriveIsReported) {
  World w;
  w.start();
  w.run(command(DriveRequest::enable, {1, 1, 1, 1}), 50);
  w.drive(0).power_cycle(w.clock.now_ns());
  w.run(command(DriveRequest::enable, {1, 1, 1, 1}), 5);
  EXPECT_FALSE(w.state.drive[0].heartbeat_ok);
  EXPECT_EQ(w.last_read, hal::Status::failed);
  EXPECT_EQ(w.base->counters().boot_ups, 1U);
}

TEST(CanopenSim, MissingTpdoIsStaleAndMissingHeartbeatIsFailed) {
  World w;
  w.start();
  const auto cmd = command(DriveRequest::enable, {1, 1, 1, 1});
  w.run(cmd, 40);
  ASSERT_EQ(w.last_read, hal::Status::ok);
  w.bus.set_drop({{0x182, 0x182}, 1, 0.0});  // every TPDO1 of node 2 is lost
  w.run(cmd, 4);
  EXPECT_EQ(w.last_read, hal::Status::stale);
  EXPECT_TRUE(w.state.drive[1].heartbeat_ok);
  EXPECT_GT(w.clock.now_ns() - w.state.drive[1].last_tpdo_ns, w.base->config().tpdo_stale_ns);
  w.bus.clear_faults();
  w.run(cmd, 2);
  EXPECT_EQ(w.last_read, hal::Status::ok);
  w.drive(3).set_heartbeat_enabled(false);  // PDOs continue, heartbeat stops
  w.run(cmd, 10);
  EXPECT_EQ(w.last_read, hal::Status::failed);
  EXPECT_FALSE(w.state.drive[3].heartbeat_ok);
  EXPECT_EQ(w.state.drive[3].state, DriveState::operation_enabled);
}

TEST(CanopenSim, MasterBusOffFailsReadAndWrite) {
  World w;
  w.start();
  w.run(command(DriveRequest::enable, {1, 1, 1, 1}), 20);
  w.bus.set_bus_off(w.master_ep->index(), true);
  w.tick(command(DriveRequest::enable, {1, 1, 1, 1}));
  EXPECT_EQ(w.last_read, hal::Status::failed);
  EXPECT_EQ(w.last_write, hal::Status::failed);
  EXPECT_GT(w.base->counters().tx_failed, 0U);
}

TEST(CanopenSim, ProfileVelocityModeAndRpmUnits) {
  MasterConfig mc;
  mc.mode = canopen::OperationMode::profile_velocity;
  mc.velocity_unit_radps = 2.0 * 3.14159265358979323846 / 60.0;  // drive works in rpm
  canopen::DriveParams dp;
  dp.velocity_unit_radps = mc.velocity_unit_radps;
  World w(mc, dp);
  w.start();
  for (int i = 0; i < 4; ++i) EXPECT_EQ(w.drive(i).mode_of_operation(), 3);
  w.run(command(DriveRequest::enable, {3.1416, 0, 0, 0}), 200);  // 30 rpm
  EXPECT_NEAR(w.drive(0).actual_velocity_radps(), 30.0 * mc.velocity_unit_radps, 1e-6);
  EXPECT_NEAR(w.state.velocity_radps[0], 3.1416, 1e-3);
}

TEST(CanopenSim, StartFailsWhenTheMasterIsBusOff) {
  World w;
  w.bus.set_bus_off(w.master_ep->index(), true);
  std::string err;
  EXPECT_FALSE(w.base->start(err));
  EXPECT_NE(err.find("bus_off"), std::string::npos) << err;
}

TEST(CanopenSim, SurvivesLossyBusAndIsDeterministic) {
  auto run = [](std::uint64_t seed) {
    SimCanBusConfig bc;
    bc.seed = seed;
    World w({}, {}, bc);
    w.start();
    w.bus.set_drop({{0x180, 0x2FF}, 0, 0.05});  // 5 % of PDOs lost
    int stale = 0;
    for (int k = 0; k < 400; ++k) {
      w.tick(command(DriveRequest::enable, {1.5, -1.5, 1.5, -1.5}));
      stale += w.last_read == hal::Status::stale ? 1 : 0;
    }
    EXPECT_NEAR(w.state.velocity_radps[0], 1.5, 1e-2);
    return std::pair<double, int>(w.drive(3).actual_position_rad(), stale);
  };
  const auto a = run(7);
  const auto b = run(7);
  EXPECT_EQ(a.first, b.first);  // bit-identical
  EXPECT_EQ(a.second, b.second);
}

}  // namespace
}  // namespace tandem::sim
