#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "emulator_rig.hpp"

namespace tandem::canopen {
namespace {

using testing::FakeBus;
constexpr std::int64_t kMs = 1'000'000;

std::vector<std::uint8_t> bytes(const hal::CanFrame& f) {
  return {f.data, f.data + f.len};
}

struct Rig : testing::EmulatorRig {
  explicit Rig(const DriveParams& p = {}) : EmulatorRig(p) {}
  void run_to(std::int64_t t) {
    for (; now < t;) {
      now = now + kMs < t ? now + kMs : t;
      drive.advance_to(now);
    }
  }
  // One cycle as the master does it: RPDO, SYNC; returns the frames the drive sent.
  std::vector<hal::CanFrame> cycle(std::uint16_t cw, std::int32_t target) {
    bus.take();
    feed(encode_rpdo1(1, {cw, target}));
    feed(encode_sync());
    run_to(now + 5 * kMs);
    return bus.take();
  }
  void make_operational() {
    ASSERT_EQ(sdo(encode_sdo_download_request(1, 0x6060, 0, 9, 1)).data[0], 0x60);
    feed(encode_nmt(NmtCommand::start, 0));
    ASSERT_EQ(drive.nmt_state(), NmtState::operational);
  }
  void enable() {
    cycle(cw::kShutdown, 0);
    cycle(cw::kSwitchOn, 0);
    cycle(cw::kEnableOperation, 0);
    ASSERT_EQ(drive.state(), DriveState::operation_enabled);
  }
  // Operational, 0x1016:01 = master 0x7F / 50 ms, then the given reaction objects (nullptr: the
  // drive's own default), enabled and running at 3 rad/s while the master's heartbeat comes
  // every 10 ms; then it stops. Returns the time of the last heartbeat; the bus is empty.
  std::int64_t run_then_lose_master(const AbortConnection* abort_connection,
                                    const CommErrorBehaviour* comm_error) {
    make_operational();
    EXPECT_EQ(write(0x1016, 1, 0x007F0032, 4), 0U);
    if (abort_connection != nullptr) {
      EXPECT_EQ(write(0x6007, 0, static_cast<std::uint16_t>(*abort_connection), 2), 0U);
    }
    if (comm_error != nullptr) {
      EXPECT_EQ(write(0x1029, 1, static_cast<std::uint8_t>(*comm_error), 1), 0U);
    }
    enable();
    feed(encode_rpdo1(1, {cw::kEnableOperation, 3000}));
    feed(encode_sync());
    for (int i = 0; i < 50; ++i) {
      feed(encode_heartbeat(0x7F, NmtState::operational));
      run_to(now + 10 * kMs);
    }
    feed(encode_heartbeat(0x7F, NmtState::operational));
    EXPECT_NEAR(drive.actual_velocity_radps(), 3.0, 1e-3);
    EXPECT_EQ(drive.state(), DriveState::operation_enabled);
    bus.take();
    return now;
  }
};

// The EMCYs among `frames` (decoded), in order.
std::vector<Emcy> emcys(const std::vector<hal::CanFrame>& frames) {
  std::vector<Emcy> out;
  for (const auto& f : frames) {
    Emcy e;
    if (classify(f).kind == FrameKind::emcy && decode_emcy(f, e) == DecodeError::ok)
      out.push_back(e);
  }
  return out;
}

TEST(DriveEmulator, BootsIntoPreOperationalWithBootUpMessage) {
  FakeBus bus;
  DriveEmulator d(3, bus, {});
  d.advance_to(10 * kMs);
  EXPECT_TRUE(bus.sent.empty());
  d.advance_to(11 * kMs);
  EXPECT_TRUE(bus.sent.empty());
  d.advance_to(12 * kMs);
  ASSERT_EQ(bus.sent.size(), 1U);
  EXPECT_EQ(bus.sent[0].id, 0x703U);
  EXPECT_EQ(bytes(bus.sent[0]), (std::vector<std::uint8_t>{0x00}));
  EXPECT_EQ(d.nmt_state(), NmtState::pre_operational);
  EXPECT_EQ(d.state(), DriveState::switch_on_disabled);
}

TEST(DriveEmulator, SdoServerAnswersByteExact) {
  Rig r;
  EXPECT_EQ(bytes(r.sdo(encode_sdo_upload_request(1, 0x1000, 0))),
            (std::vector<std::uint8_t>{0x43, 0x00, 0x10, 0x00, 0x92, 0x01, 0x02, 0x00}));
  const hal::CanFrame ack = r.sdo(encode_sdo_download_request(1, 0x6060, 0, 9, 1));
  EXPECT_EQ(ack.id, 0x581U);
  EXPECT_EQ(bytes(ack), (std::vector<std::uint8_t>{0x60, 0x60, 0x60, 0x00, 0, 0, 0, 0}));
  EXPECT_EQ(bytes(r.sdo(encode_sdo_upload_request(1, 0x6061, 0))),
            (std::vector<std::uint8_t>{0x4F, 0x61, 0x60, 0x00, 0x09, 0, 0, 0}));
  EXPECT_EQ(r.sdo(encode_sdo_download_request(1, 0x1017, 0, 20, 2)).data[0], 0x60);
  EXPECT_EQ(r.drive.producer_heartbeat_ms(), 20);
  EXPECT_EQ(r.sdo(encode_sdo_download_request(1, 0x1016, 1, 0x007F0032, 4)).data[0], 0x60);
  EXPECT_EQ(r.drive.consumer_heartbeat(), 0x007F0032U);
  EXPECT_EQ(bytes(r.sdo(encode_sdo_upload_request(1, 0x6041, 0))),
            (std::vector<std::uint8_t>{0x4B, 0x41, 0x60, 0x00, 0x40, 0x02, 0, 0}));
}

TEST(DriveEmulator, SdoServerAbortsWithCia301Codes) {
  Rig r;
  auto abort_of = [&](const hal::CanFrame& req) {
    const hal::CanFrame a = r.sdo(req);
    EXPECT_EQ(a.data[0], 0x80);
    return get_u32(&a.data[4]);
  };
  EXPECT_EQ(abort_of(encode_sdo_upload_request(1, 0x2000, 0)), sdo_abort::kNoObject);
  EXPECT_EQ(abort_of(encode_sdo_download_request(1, 0x6041, 0, 1, 2)), sdo_abort::kReadOnly);
  EXPECT_EQ(abort_of(encode_sdo_download_request(1, 0x6060, 0, 5, 1)), sdo_abort::kInvalidValue);
  EXPECT_EQ(abort_of(encode_sdo_download_request(1, 0x6060, 0, 9, 2)), sdo_abort::kLengthTooHigh);
  EXPECT_EQ(abort_of(encode_sdo_download_request(1, 0x1016, 1, 9, 2)), sdo_abort::kLengthTooLow);
  EXPECT_EQ(abort_of(encode_sdo_upload_request(1, 0x6060, 1)), sdo_abort::kNoSubindex);
  hal::CanFrame seg = encode_sdo_download_request(1, 0x6060, 0, 9, 1);
  seg.data[0] = 0x21;  // segmented download
  EXPECT_EQ(abort_of(seg), sdo_abort::kUnknownCommand);
  EXPECT_EQ(r.drive.counters().sdo_aborts, 7U);
  // Another node's request is not answered; a malformed request is counted, not answered.
  r.bus.take();
  r.feed(encode_sdo_upload_request(2, 0x1000, 0));
  hal::CanFrame short_req = encode_sdo_upload_request(1, 0x1000, 0);
  short_req.len = 4;
  r.feed(short_req);
  EXPECT_TRUE(r.bus.take().empty());
  EXPECT_EQ(r.drive.counters().malformed, 1U);
}

TEST(DriveEmulator, PdoOnlyWhenOperationalAndTpdoAfterSync) {
  Rig r;
  EXPECT_TRUE(r.cycle(cw::kShutdown, 0).empty());  // pre-operational: no PDOs
  EXPECT_EQ(r.drive.state(), DriveState::switch_on_disabled);
  r.make_operational();
  const auto out = r.cycle(cw::kShutdown, 0);
  ASSERT_EQ(out.size(), 2U);
  EXPECT_EQ(out[0].id, 0x181U);
  EXPECT_EQ(out[1].id, 0x281U);
  std::uint8_t node = 0;
  VelocityTpdo1 t;
  ASSERT_EQ(decode_tpdo1(out[0], node, t), DecodeError::ok);
  EXPECT_EQ(decode_statusword(t.statusword), DriveState::ready_to_switch_on);
}

TEST(DriveEmulator, VelocityFollowsFirstOrderLag) {
  DriveParams p;
  p.time_constant_s = 0.05;
  p.max_accel_radps2 = 1000.0;
  Rig r(p);
  r.make_operational();
  r.enable();
  r.feed(encode_rpdo1(1, {cw::kEnableOperation, 2000}));  // 2 rad/s
  r.feed(encode_sync());
  const std::int64_t t0 = r.now;
  r.run_to(t0 + 50 * kMs);  // one time constant
  EXPECT_NEAR(r.drive.actual_velocity_radps(), 2.0 * (1.0 - std::exp(-1.0)), 0.01);
  r.run_to(t0 + 500 * kMs);
  EXPECT_NEAR(r.drive.actual_velocity_radps(), 2.0, 1e-3);
  // Position is the integral: 2 * (T - tau * (1 - e^{-T/tau})) for T = 0.5 s.
  EXPECT_NEAR(r.drive.actual_position_rad(), 2.0 * (0.5 - 0.05 * (1.0 - std::exp(-10.0))), 2e-3);
}

TEST(DriveEmulator, AccelerationIsLimited) {
  DriveParams p;
  p.max_accel_radps2 = 20.0;
  Rig r(p);
  r.make_operational();
  r.enable();
  r.feed(encode_rpdo1(1, {cw::kEnableOperation, 30000}));
  r.feed(encode_sync());
  r.run_to(r.now + 100 * kMs);
  EXPECT_NEAR(r.drive.actual_velocity_radps(), 2.0, 1e-6);
}

TEST(DriveEmulator, QuickStopRampsDownThenSwitchOnDisabled) {
  DriveParams p;
  p.quick_stop_decel_radps2 = 50.0;
  Rig r(p);
  r.make_operational();
  r.enable();
  r.feed(encode_rpdo1(1, {cw::kEnableOperation, 5000}));
  r.feed(encode_sync());
  r.run_to(r.now + 1000 * kMs);
  ASSERT_NEAR(r.drive.actual_velocity_radps(), 5.0, 1e-3);
  r.cycle(cw::kQuickStop, 5000);
  EXPECT_EQ(r.drive.state(), DriveState::quick_stop_active);
  r.run_to(r.now + 95 * kMs);  // 5 rad/s at 50 rad/s^2 = 100 ms in total
  EXPECT_EQ(r.drive.state(), DriveState::switch_on_disabled);
  EXPECT_LT(std::fabs(r.drive.actual_velocity_radps()), 0.01);
}

TEST(DriveEmulator, HeartbeatProducerPeriod) {
  Rig r;
  r.sdo(encode_sdo_download_request(1, 0x1017, 0, 10, 2));
  r.bus.take();
  r.run_to(r.now + 100 * kMs);
  const auto out = r.bus.take();
  ASSERT_EQ(out.size(), 10U);
  for (const auto& f : out) {
    EXPECT_EQ(f.id, 0x701U);
    EXPECT_EQ(f.data[0], 0x7F);
  }
  r.drive.set_heartbeat_enabled(false);
  r.run_to(r.now + 100 * kMs);
  EXPECT_TRUE(r.bus.take().empty());
}

TEST(DriveEmulator, ConsumerHeartbeatTimeoutFaultsAndRecovers) {
  Rig r;
  r.make_operational();
  ASSERT_EQ(r.write(0x1029, 1, 1, 1), 0U);  // no NMT change: the fault reset goes by RPDO
  r.sdo(encode_sdo_download_request(1, 0x1016, 1, 0x007F0032, 4));  // master 0x7F, 50 ms
  r.enable();
  r.feed(encode_heartbeat(0x7F, NmtState::operational));
  r.run_to(r.now + 40 * kMs);
  r.feed(encode_heartbeat(0x7F, NmtState::operational));
  const std::int64_t last = r.now;
  r.bus.take();
  r.run_to(last + 50 * kMs);
  EXPECT_EQ(r.drive.state(), DriveState::operation_enabled);
  r.run_to(last + 51 * kMs);
  EXPECT_EQ(r.drive.counters().heartbeat_timeouts, 1U);
  const auto out = r.bus.take();
  ASSERT_EQ(out.size(), 1U);
  Emcy e;
  ASSERT_EQ(decode_emcy(out[0], e), DecodeError::ok);
  EXPECT_EQ(e.error_code, kEmcyHeartbeat);
  EXPECT_NE(e.error_register & kErrRegCommunication, 0);
  r.run_to(r.now + 5 * kMs);
  EXPECT_EQ(r.drive.state(), DriveState::fault);
  // Fault reset does nothing while the master is silent ...
  r.cycle(0x00, 0);
  r.cycle(cw::kFaultReset, 0);
  EXPECT_EQ(r.drive.state(), DriveState::fault);
  // ... and works once its heartbeat is back.
  r.feed(encode_heartbeat(0x7F, NmtState::operational));
  r.cycle(0x00, 0);
  const auto reset = r.cycle(cw::kFaultReset, 0);
  EXPECT_EQ(r.drive.state(), DriveState::switch_on_disabled);
  bool error_reset_emcy = false;
  for (const auto& f : reset) {
    if (f.id == 0x081 && decode_emcy(f, e) == DecodeError::ok && e.error_code == 0) {
      error_reset_emcy = true;
    }
  }
  EXPECT_TRUE(error_reset_emcy);
}

TEST(DriveEmulator, InjectedFaultSendsEmcyAndPersistentBlocksReset) {
  Rig r;
  r.make_operational();
  r.enable();
  r.bus.take();
  r.drive.inject_fault(kEmcyOverTemperature, kErrRegTemperature, true);
  auto out = r.bus.take();
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(bytes(out[0]), (std::vector<std::uint8_t>{0x10, 0x42, 0x09, 0, 0, 0, 0, 0}));
  EXPECT_EQ(r.drive.state(), DriveState::fault_reaction_active);
  r.run_to(r.now + kMs);
  EXPECT_EQ(r.drive.state(), DriveState::fault);
  r.cycle(0x00, 0);
  r.cycle(cw::kFaultReset, 0);
  EXPECT_EQ(r.drive.state(), DriveState::fault);
  r.drive.clear_fault_cause();
  r.cycle(cw::kFaultReset, 0);
  EXPECT_EQ(r.drive.state(), DriveState::fault);  // no edge: bit 7 was already high
  r.cycle(0x00, 0);
  r.cycle(cw::kFaultReset, 0);
  EXPECT_EQ(r.drive.state(), DriveState::switch_on_disabled);
}

TEST(DriveEmulator, KilledDriveIsSilentAndCorruptionShowsInStatusword) {
  Rig r;
  r.make_operational();
  r.drive.set_statusword_corruption(0x0008);
  auto out = r.cycle(cw::kShutdown, 0);
  ASSERT_EQ(out.size(), 2U);
  EXPECT_EQ(decode_statusword(get_u16(out[0].data)), DriveState::unknown);  // 0x39: no such state
  r.drive.set_statusword_corruption(0);
  r.drive.kill();
  EXPECT_TRUE(r.cycle(cw::kSwitchOn, 0).empty());
  EXPECT_EQ(r.drive.state(), DriveState::ready_to_switch_on);  // the command never arrived
  r.drive.power_cycle(r.now);
  r.run_to(r.now + 3 * kMs);
  out = r.bus.take();
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(out[0].id, 0x701U);  // boot-up again
  EXPECT_EQ(r.drive.nmt_state(), NmtState::pre_operational);
}

TEST(DriveEmulator, NmtStopWhileEnabledReactsAsConfiguredAndResetNodeReboots) {
  Rig r;
  r.make_operational();
  ASSERT_EQ(r.write(0x6007, 0, 3, 2), 0U);  // quick stop
  r.enable();
  r.feed(encode_rpdo1(1, {cw::kEnableOperation, 3000}));
  r.feed(encode_sync());
  r.run_to(r.now + 300 * kMs);
  r.feed(encode_nmt(NmtCommand::stop, 1));
  EXPECT_EQ(r.drive.nmt_state(), NmtState::stopped);
  EXPECT_EQ(r.drive.state(), DriveState::quick_stop_active);
  r.run_to(r.now + 200 * kMs);
  EXPECT_EQ(r.drive.state(), DriveState::switch_on_disabled);
  EXPECT_TRUE(r.cycle(cw::kShutdown, 0).empty());  // stopped: no PDO
  r.feed(encode_nmt(NmtCommand::reset_node, 0));
  EXPECT_EQ(r.drive.mode_of_operation(), 0);
  r.run_to(r.now + 3 * kMs);
  EXPECT_EQ(r.drive.nmt_state(), NmtState::pre_operational);
  EXPECT_EQ(r.drive.abort_connection(), kAbortConnectionDefault);  // reset with the application
  // With the default, fault signal, the same NMT stop is a fault (EMCY 0x8100).
  r.make_operational();
  r.enable();
  r.cycle(cw::kEnableOperation, 3000);
  r.run_to(r.now + 300 * kMs);
  r.bus.take();
  r.feed(encode_nmt(NmtCommand::stop, 0));
  EXPECT_EQ(r.drive.state(), DriveState::fault_reaction_active);
  const auto e = emcys(r.bus.take());
  ASSERT_EQ(e.size(), 1U);
  EXPECT_EQ(e[0].error_code, kEmcyCommunication);
  r.run_to(r.now + 200 * kMs);
  EXPECT_EQ(r.drive.state(), DriveState::fault);
  EXPECT_LT(std::fabs(r.drive.actual_velocity_radps()), 0.01);
}

TEST(DriveEmulator, ReactionObjectsHaveTheProfilesDefaultsAndResetWithTheirArea) {
  Rig r;
  EXPECT_EQ(r.read(0x6007, 0), 1U);  // CiA 402: fault signal
  EXPECT_EQ(r.read(0x1029, 0), 1U);  // highest sub-index
  EXPECT_EQ(r.read(0x1029, 1), 0U);  // CiA 301: pre-operational
  EXPECT_EQ(r.read(0x1016, 1), 0U);  // no consumer
  EXPECT_EQ(r.drive.abort_connection(), AbortConnection::fault_signal);
  EXPECT_EQ(r.drive.comm_error_behaviour(), CommErrorBehaviour::pre_operational);
  ASSERT_EQ(r.write(0x6007, 0, 2, 2), 0U);
  ASSERT_EQ(r.write(0x1029, 1, 2, 1), 0U);
  EXPECT_EQ(r.read(0x6007, 0), 2U);
  EXPECT_EQ(r.read(0x1029, 1), 2U);
  // Reset communication restores the 0x1xxx objects only, reset node every object.
  r.feed(encode_nmt(NmtCommand::reset_communication, 0));
  r.run_to(r.now + 3 * kMs);
  EXPECT_EQ(r.read(0x1029, 1), 0U);
  EXPECT_EQ(r.read(0x6007, 0), 2U);
  r.feed(encode_nmt(NmtCommand::reset_node, 0));
  r.run_to(r.now + 3 * kMs);
  EXPECT_EQ(r.read(0x6007, 0), 1U);
}

TEST(DriveEmulator, ReactionObjectsRefuseWhatTheyDoNotImplement) {
  Rig r;
  EXPECT_EQ(r.write(0x6007, 0, 4, 2), sdo_abort::kInvalidValue);       // reserved
  EXPECT_EQ(r.write(0x6007, 0, 0xFFFF, 2), sdo_abort::kInvalidValue);  // -1: manufacturer's
  EXPECT_EQ(r.write(0x6007, 0, 1, 1), sdo_abort::kLengthTooLow);       // int16
  EXPECT_EQ(r.write(0x6007, 1, 1, 2), sdo_abort::kNoSubindex);
  EXPECT_EQ(r.write(0x1029, 1, 3, 1), sdo_abort::kInvalidValue);
  EXPECT_EQ(r.write(0x1029, 1, 0x80, 1), sdo_abort::kInvalidValue);
  EXPECT_EQ(r.write(0x1029, 0, 1, 1), sdo_abort::kReadOnly);
  EXPECT_EQ(r.write(0x1029, 2, 1, 1), sdo_abort::kNoSubindex);
  EXPECT_EQ(r.write(0x1029, 1, 1, 2), sdo_abort::kLengthTooHigh);
  EXPECT_EQ(r.drive.abort_connection(), AbortConnection::fault_signal);  // unchanged
  EXPECT_EQ(r.drive.comm_error_behaviour(), CommErrorBehaviour::pre_operational);
}

// 0x6007 decides the power stage's reaction to a lost master heartbeat (0x1029:01 = no change
// here, so only the power stage differs); the EMCY 0x8130 goes out whatever it is.
TEST(DriveEmulator, LostMasterWithAbortConnectionFaultSignal) {
  Rig r;
  const AbortConnection a = AbortConnection::fault_signal;
  const CommErrorBehaviour c = CommErrorBehaviour::no_change;
  const std::int64_t last = r.run_then_lose_master(&a, &c);
  r.run_to(last + 51 * kMs);
  EXPECT_EQ(r.drive.counters().heartbeat_timeouts, 1U);
  EXPECT_EQ(r.drive.state(), DriveState::fault_reaction_active);
  const auto e = emcys(r.bus.take());
  ASSERT_EQ(e.size(), 1U);
  EXPECT_EQ(e[0].error_code, kEmcyHeartbeat);
  r.run_to(r.now + 100 * kMs);  // 3 rad/s at 80 rad/s^2: 38 ms
  EXPECT_EQ(r.drive.state(), DriveState::fault);
  EXPECT_LT(std::fabs(r.drive.actual_velocity_radps()), 0.01);
  EXPECT_EQ(r.drive.nmt_state(), NmtState::operational);
}

TEST(DriveEmulator, LostMasterWithAbortConnectionQuickStop) {
  Rig r;
  const AbortConnection a = AbortConnection::quick_stop;
  const CommErrorBehaviour c = CommErrorBehaviour::no_change;
  const std::int64_t last = r.run_then_lose_master(&a, &c);
  r.run_to(last + 51 * kMs);
  EXPECT_EQ(r.drive.state(), DriveState::quick_stop_active);
  auto e = emcys(r.bus.take());
  ASSERT_EQ(e.size(), 1U);
  EXPECT_EQ(e[0].error_code, kEmcyHeartbeat);
  EXPECT_NE(e[0].error_register & kErrRegCommunication, 0);
  r.run_to(r.now + 20 * kMs);
  EXPECT_GT(std::fabs(r.drive.actual_velocity_radps()), 0.5);  // still ramping
  r.run_to(r.now + 80 * kMs);
  EXPECT_EQ(r.drive.state(), DriveState::switch_on_disabled);
  EXPECT_LT(std::fabs(r.drive.actual_velocity_radps()), 0.01);
  // Heartbeats back: not a fault, so the error is reset at once (EMCY 0x0000).
  r.bus.take();
  r.feed(encode_heartbeat(0x7F, NmtState::operational));
  e = emcys(r.bus.take());
  ASSERT_EQ(e.size(), 1U);
  EXPECT_EQ(e[0].error_code, kEmcyNoError);
  EXPECT_EQ(r.drive.state(), DriveState::switch_on_disabled);
}

TEST(DriveEmulator, LostMasterWithAbortConnectionDisableVoltage) {
  Rig r;
  const AbortConnection a = AbortConnection::disable_voltage;
  const CommErrorBehaviour c = CommErrorBehaviour::no_change;
  const std::int64_t last = r.run_then_lose_master(&a, &c);
  r.run_to(last + 51 * kMs);
  EXPECT_EQ(r.drive.state(), DriveState::switch_on_disabled);  // at once: power off
  EXPECT_GT(std::fabs(r.drive.actual_velocity_radps()), 2.5);  // coasting from 3 rad/s
  ASSERT_EQ(emcys(r.bus.take()).size(), 1U);
  r.run_to(r.now + 500 * kMs);
  EXPECT_LT(std::fabs(r.drive.actual_velocity_radps()), 0.01);
  EXPECT_EQ(r.drive.state(), DriveState::switch_on_disabled);
}

TEST(DriveEmulator, LostMasterWithAbortConnectionNoAction) {
  Rig r;
  const AbortConnection a = AbortConnection::no_action;
  const CommErrorBehaviour c = CommErrorBehaviour::no_change;
  const std::int64_t last = r.run_then_lose_master(&a, &c);
  r.run_to(last + 300 * kMs);
  EXPECT_EQ(r.drive.counters().heartbeat_timeouts, 1U);
  EXPECT_EQ(r.drive.state(), DriveState::operation_enabled);
  EXPECT_NEAR(r.drive.actual_velocity_radps(), 3.0, 1e-3);  // keeps running: never on a robot
  const auto e = emcys(r.bus.take());
  ASSERT_EQ(e.size(), 1U);
  EXPECT_EQ(e[0].error_code, kEmcyHeartbeat);
}

// 0x1029:01 decides the NMT reaction (0x6007 = no action here, so only the NMT state differs).
TEST(DriveEmulator, LostMasterWithCommErrorPerValue) {
  const AbortConnection a = AbortConnection::no_action;
  {
    Rig r;
    const CommErrorBehaviour c = CommErrorBehaviour::pre_operational;
    r.run_to(r.run_then_lose_master(&a, &c) + 51 * kMs);
    EXPECT_EQ(r.drive.nmt_state(), NmtState::pre_operational);
    EXPECT_TRUE(r.cycle(cw::kEnableOperation, 0).empty());  // no PDOs any more
    EXPECT_EQ(r.read(0x1029, 1), 0U);                       // SDO still served
  }
  {
    Rig r;
    const CommErrorBehaviour c = CommErrorBehaviour::no_change;
    r.run_to(r.run_then_lose_master(&a, &c) + 51 * kMs);
    EXPECT_EQ(r.drive.nmt_state(), NmtState::operational);
    EXPECT_EQ(r.cycle(cw::kEnableOperation, 3000).size(), 2U);  // TPDO1 + TPDO2
  }
  {
    Rig r;
    const CommErrorBehaviour c = CommErrorBehaviour::stopped;
    r.run_to(r.run_then_lose_master(&a, &c) + 51 * kMs);
    EXPECT_EQ(r.drive.nmt_state(), NmtState::stopped);
    const auto out = r.bus.take();
    ASSERT_EQ(emcys(out).size(), 1U);  // sent before it stopped
    r.feed(encode_sdo_upload_request(1, 0x1029, 1));
    EXPECT_TRUE(r.bus.take().empty());  // stopped: no SDO
  }
}

// Never configured: the profiles' defaults act, fault signal and pre-operational.
TEST(DriveEmulator, LostMasterBeforeConfigurationReactsWithTheDefaults) {
  Rig r;
  const std::int64_t last = r.run_then_lose_master(nullptr, nullptr);
  r.run_to(last + 51 * kMs);
  EXPECT_EQ(r.drive.state(), DriveState::fault_reaction_active);
  EXPECT_EQ(r.drive.nmt_state(), NmtState::pre_operational);
  r.run_to(r.now + 100 * kMs);
  EXPECT_EQ(r.drive.state(), DriveState::fault);
  EXPECT_LT(std::fabs(r.drive.actual_velocity_radps()), 0.01);
}

TEST(DriveEmulator, MalformedRpdoIsCountedAndIgnored) {
  Rig r;
  r.make_operational();
  hal::CanFrame bad = encode_rpdo1(1, {cw::kShutdown, 0});
  bad.len = 3;
  r.feed(bad);
  r.feed(encode_sync());
  EXPECT_EQ(r.drive.counters().malformed, 1U);
  EXPECT_EQ(r.drive.state(), DriveState::switch_on_disabled);
}

}  // namespace
}  // namespace tandem::canopen
