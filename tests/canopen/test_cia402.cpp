#include <gtest/gtest.h>

#include "hal/canopen/cia402.hpp"

namespace tandem::canopen {
namespace {

using hal::DriveRequest;

TEST(Cia402Statusword, BitMaskTable) {
  struct Row {
    std::uint16_t sw;
    DriveState state;
  };
  // Typical drive values, with the "don't care" bits (4, 5, 7, 9..15) set in several rows.
  const Row rows[] = {
      {0x0000, DriveState::not_ready_to_switch_on},
      {0x0020, DriveState::not_ready_to_switch_on},
      {0x0040, DriveState::switch_on_disabled},
      {0x0250, DriveState::switch_on_disabled},
      {0x0270, DriveState::switch_on_disabled},
      {0x0021, DriveState::ready_to_switch_on},
      {0x0231, DriveState::ready_to_switch_on},
      {0x0023, DriveState::switched_on},
      {0x0233, DriveState::switched_on},
      {0x0027, DriveState::operation_enabled},
      {0x0637, DriveState::operation_enabled},
      {0x0007, DriveState::quick_stop_active},
      {0x0217, DriveState::quick_stop_active},
      {0x000F, DriveState::fault_reaction_active},
      {0x003F, DriveState::fault_reaction_active},
      {0x0008, DriveState::fault},
      {0x0238, DriveState::fault},
      {0x00A8, DriveState::fault},
      {0x0001, DriveState::unknown},  // ready bit without quick-stop bit
      {0x0041, DriveState::unknown},  // switch on disabled + ready: not in the table
      {0x0003, DriveState::unknown},
  };
  for (const Row& r : rows) {
    EXPECT_EQ(decode_statusword(r.sw), r.state) << std::hex << "sw=0x" << r.sw;
  }
}

TEST(Cia402Statusword, EncodeDecodeRoundTrip) {
  for (DriveState s :
       {DriveState::not_ready_to_switch_on, DriveState::switch_on_disabled,
        DriveState::ready_to_switch_on, DriveState::switched_on, DriveState::operation_enabled,
        DriveState::quick_stop_active, DriveState::fault_reaction_active, DriveState::fault}) {
    EXPECT_EQ(decode_statusword(encode_statusword(s)), s) << to_string(s);
  }
}

TEST(Cia402Controlword, CommandTable) {
  EXPECT_EQ(decode_controlword(0x0006), Command::shutdown);
  EXPECT_EQ(decode_controlword(0x000E), Command::shutdown);
  EXPECT_EQ(decode_controlword(0x0007), Command::switch_on);
  EXPECT_EQ(decode_controlword(0x000F), Command::enable_operation);
  EXPECT_EQ(decode_controlword(0x0000), Command::disable_voltage);
  EXPECT_EQ(decode_controlword(0x000D), Command::disable_voltage);
  EXPECT_EQ(decode_controlword(0x0002), Command::quick_stop);
  EXPECT_EQ(decode_controlword(0x000B), Command::quick_stop);
  EXPECT_EQ(decode_controlword(0x008F), Command::enable_operation);
}

struct Transition {
  const char* name;
  DriveState from;
  std::uint16_t cw;
  DriveState to;
};

TEST(Cia402Transitions, EveryTransitionOfTheStandard) {
  using S = DriveState;
  const Transition table[] = {
      {"T2", S::switch_on_disabled, cw::kShutdown, S::ready_to_switch_on},
      {"T3", S::ready_to_switch_on, cw::kSwitchOn, S::switched_on},
      {"T3 via 0x0F", S::ready_to_switch_on, cw::kEnableOperation, S::switched_on},
      {"T4", S::switched_on, cw::kEnableOperation, S::operation_enabled},
      {"T5", S::operation_enabled, cw::kDisableOperation, S::switched_on},
      {"T6", S::switched_on, cw::kShutdown, S::ready_to_switch_on},
      {"T7 disable", S::ready_to_switch_on, cw::kDisableVoltage, S::switch_on_disabled},
      {"T7 quick stop", S::ready_to_switch_on, cw::kQuickStop, S::switch_on_disabled},
      {"T8", S::operation_enabled, cw::kShutdown, S::ready_to_switch_on},
      {"T9", S::operation_enabled, cw::kDisableVoltage, S::switch_on_disabled},
      {"T10 disable", S::switched_on, cw::kDisableVoltage, S::switch_on_disabled},
      {"T10 quick stop", S::switched_on, cw::kQuickStop, S::switch_on_disabled},
      {"T11", S::operation_enabled, cw::kQuickStop, S::quick_stop_active},
      {"T12", S::quick_stop_active, cw::kDisableVoltage, S::switch_on_disabled},
      {"hold sod", S::switch_on_disabled, cw::kEnableOperation, S::switch_on_disabled},
      {"hold enabled", S::operation_enabled, cw::kEnableOperation, S::operation_enabled},
      {"hold quick stop", S::quick_stop_active, cw::kEnableOperation, S::quick_stop_active},
      {"fault w/o edge", S::fault, cw::kFaultReset, S::fault},
      {"fault reaction", S::fault_reaction_active, cw::kFaultReset, S::fault_reaction_active},
      {"not ready", S::not_ready_to_switch_on, cw::kShutdown, S::not_ready_to_switch_on},
  };
  for (const Transition& t : table) {
    EXPECT_EQ(next_state(t.from, t.cw, false, false), t.to) << t.name;
  }
  EXPECT_EQ(next_state(DriveState::fault, cw::kFaultReset, true, false),
            DriveState::switch_on_disabled);  // T15
  EXPECT_EQ(next_state(DriveState::fault, cw::kFaultReset, true, true), DriveState::fault);
}

// A minimal drive that applies the master's controlword with next_state() each cycle.
struct LoopDrive {
  DriveState state = DriveState::switch_on_disabled;
  std::uint16_t last_cw = 0;
  bool cause = false;
  void apply(std::uint16_t c) {
    const bool edge = (c & 0x80) != 0 && (last_cw & 0x80) == 0;
    state = next_state(state, c, edge, cause);
    last_cw = c;
  }
  std::uint16_t sw() const { return encode_statusword(state); }
};

TEST(Cia402PowerStateMachine, EnableSequenceIs06_07_0F) {
  PowerStateMachine psm;
  LoopDrive d;
  std::vector<std::uint16_t> sent;
  for (int i = 0; i < 5; ++i) {
    const std::uint16_t c = psm.step(DriveRequest::enable, d.sw(), i * 5'000'000);
    sent.push_back(c);
    d.apply(c);
  }
  EXPECT_EQ(sent, (std::vector<std::uint16_t>{0x06, 0x07, 0x0F, 0x0F, 0x0F}));
  EXPECT_EQ(d.state, DriveState::operation_enabled);
}

TEST(Cia402PowerStateMachine, QuickStopThenReenableGoesThroughSwitchOnDisabled) {
  PowerStateMachine psm;
  LoopDrive d;
  d.state = DriveState::operation_enabled;
  EXPECT_EQ(psm.step(DriveRequest::quick_stop, d.sw(), 0), cw::kQuickStop);
  d.apply(cw::kQuickStop);
  EXPECT_EQ(d.state, DriveState::quick_stop_active);
  // Enabling out of quick stop: disable voltage first, then the normal sequence.
  std::vector<std::uint16_t> sent;
  for (int i = 0; i < 5; ++i) {
    const std::uint16_t c = psm.step(DriveRequest::enable, d.sw(), i);
    sent.push_back(c);
    d.apply(c);
  }
  EXPECT_EQ(sent, (std::vector<std::uint16_t>{0x00, 0x06, 0x07, 0x0F, 0x0F}));
  EXPECT_EQ(d.state, DriveState::operation_enabled);
}

TEST(Cia402PowerStateMachine, DisableShutsDownToReady) {
  PowerStateMachine psm;
  LoopDrive d;
  d.state = DriveState::operation_enabled;
  const std::uint16_t c = psm.step(DriveRequest::disable, d.sw(), 0);
  EXPECT_EQ(c, cw::kShutdown);
  d.apply(c);
  EXPECT_EQ(d.state, DriveState::ready_to_switch_on);
  EXPECT_EQ(psm.step(DriveRequest::disable, encode_statusword(DriveState::quick_stop_active), 1),
            cw::kDisableVoltage);
}

TEST(Cia402PowerStateMachine, FaultIsNeverResetByEnable) {
  PowerStateMachine psm;
  LoopDrive d;
  d.state = DriveState::fault;
  for (int i = 0; i < 10; ++i) {
    const std::uint16_t c = psm.step(DriveRequest::enable, d.sw(), i);
    EXPECT_EQ(c & cw::kFaultResetBit, 0);
    d.apply(c);
  }
  EXPECT_EQ(d.state, DriveState::fault);
}

TEST(Cia402PowerStateMachine, FaultResetRisingEdgeWithConfirmation) {
  PowerStateMachine psm;
  LoopDrive d;
  d.state = DriveState::fault;
  d.last_cw = 0x80;  // bit 7 already high from an earlier attempt: an edge needs a low phase
  std::vector<std::uint16_t> sent;
  for (int i = 0; i < 4; ++i) {
    const std::uint16_t c = psm.step(DriveRequest::fault_reset, d.sw(), i);
    sent.push_back(c);
    d.apply(c);
  }
  EXPECT_EQ(sent[0], 0x00);
  EXPECT_EQ(sent[1], 0x80);
  EXPECT_EQ(d.state, DriveState::switch_on_disabled);
  EXPECT_TRUE(psm.fault_reset_confirmed());
  EXPECT_EQ(psm.fault_reset_attempts(), 1);
  // Then enabling works.
  for (int i = 0; i < 4; ++i) d.apply(psm.step(DriveRequest::enable, d.sw(), 10 + i));
  EXPECT_EQ(d.state, DriveState::operation_enabled);
}

TEST(Cia402PowerStateMachine, FaultResetRetriedWithFreshEdgeWhileCauseRemains) {
  PowerStateMachine psm(20);  // retry after 20 ns of "time"
  LoopDrive d;
  d.state = DriveState::fault;
  d.cause = true;
  int edges = 0;
  std::uint16_t prev = 0;
  for (int t = 0; t < 100; t += 5) {
    const std::uint16_t c = psm.step(DriveRequest::fault_reset, d.sw(), t);
    if ((c & 0x80) != 0 && (prev & 0x80) == 0) ++edges;
    prev = c;
    d.apply(c);
  }
  EXPECT_EQ(d.state, DriveState::fault);
  EXPECT_FALSE(psm.fault_reset_confirmed());
  EXPECT_GE(edges, 3);
  EXPECT_EQ(psm.fault_reset_attempts(), edges);
  d.cause = false;
  for (int t = 100; t < 200; t += 5) d.apply(psm.step(DriveRequest::fault_reset, d.sw(), t));
  EXPECT_EQ(d.state, DriveState::switch_on_disabled);
  EXPECT_TRUE(psm.fault_reset_confirmed());
  // A new fault clears the confirmation.
  psm.step(DriveRequest::enable, encode_statusword(DriveState::fault), 300);
  EXPECT_FALSE(psm.fault_reset_confirmed());
}

TEST(Cia402PowerStateMachine, UnknownStatusIsSafe) {
  PowerStateMachine psm;
  EXPECT_EQ(psm.step(DriveRequest::enable, 0x0001, 0), cw::kDisableVoltage);
  EXPECT_EQ(psm.step(DriveRequest::fault_reset, 0x0001, 1), cw::kDisableVoltage);
  EXPECT_FALSE(psm.fault_reset_confirmed());
}

// A drive that falls out of operation enabled by itself (lost DC link, a drive-internal stop)
// stays off under the same enable request; only a new request (disable, then enable: a new arm)
// walks it up again.
TEST(Cia402PowerStateMachine, DropOutIsNeverReenabledBySameRequest) {
  PowerStateMachine psm;
  LoopDrive d;
  for (int i = 0; i < 4; ++i) d.apply(psm.step(DriveRequest::enable, d.sw(), i));
  ASSERT_EQ(d.state, DriveState::operation_enabled);
  EXPECT_FALSE(psm.dropped_out());
  d.state = DriveState::switch_on_disabled;  // the drive switched itself off
  for (int i = 0; i < 10; ++i) {
    EXPECT_EQ(psm.step(DriveRequest::enable, d.sw(), 10 + i), cw::kDisableVoltage);
    d.apply(psm.last_controlword());
  }
  EXPECT_EQ(d.state, DriveState::switch_on_disabled);
  EXPECT_TRUE(psm.dropped_out());
  d.apply(psm.step(DriveRequest::disable, d.sw(), 30));
  EXPECT_FALSE(psm.dropped_out());
  for (int i = 0; i < 4; ++i) d.apply(psm.step(DriveRequest::enable, d.sw(), 40 + i));
  EXPECT_EQ(d.state, DriveState::operation_enabled);
}

}  // namespace
}  // namespace tandem::canopen
