// The operator's panel on the bus (hal/canopen/input_node.hpp): the master-side decoder against
// the node emulator: fail-safe until the node is heard and operational, buttons as one command
// per press, e-stop as a level, a silent node as a lost input (e-stop).
#include <gtest/gtest.h>

#include "fake_bus.hpp"
#include "hal/canopen/input_node.hpp"

namespace tandem::canopen {
namespace {

using testing::FakeBus;
using testing::ManualClock;
constexpr std::int64_t kMs = 1'000'000;

struct Rig {
  FakeBus node_bus, master_bus;
  ManualClock clock;
  InputNodeEmulator node{10, node_bus};
  CanInputNode panel{clock, InputNodeConfig{}};
  Rig() { node_bus.peer = &master_bus; }
  // Time passes to `t_ms`: the node runs, the master side takes what arrived.
  void at(std::int64_t t_ms) {
    clock.now = t_ms * kMs;
    node.advance_to(clock.now);
    hal::CanFrame f;
    while (master_bus.receive(f)) panel.on_frame(f);
  }
  hal::OperatorInputs read(hal::Status* st = nullptr) {
    hal::OperatorInputs in;
    const hal::Status s = panel.read(in);
    if (st != nullptr) *st = s;
    return in;
  }
  void start_node() { node.on_frame(encode_nmt(NmtCommand::start, 0), clock.now); }
};

}  // namespace

TEST(InputNode, LostUntilHeardAndOperational) {
  Rig r;
  hal::Status st{};
  EXPECT_TRUE(r.read(&st).estop);
  EXPECT_EQ(st, hal::Status::failed);
  r.at(1);  // boot-up, pre-operational: still not an input
  r.at(60);
  EXPECT_TRUE(r.read(&st).estop);
  EXPECT_EQ(st, hal::Status::failed);
  r.start_node();
  r.at(61);
  const hal::OperatorInputs in = r.read(&st);
  EXPECT_EQ(st, hal::Status::ok);
  EXPECT_FALSE(in.estop);
  EXPECT_TRUE(in.enable_held);
  EXPECT_EQ(in.command, hal::OperatorCommand::none);
}

TEST(InputNode, ButtonsAreOneCommandPerPress) {
  Rig r;
  r.at(1);
  r.start_node();
  r.at(2);
  r.node.set_inputs(panel::kEstopReleased | panel::kEnableHeld | panel::kArm, r.clock.now);
  r.at(3);
  EXPECT_EQ(r.read().command, hal::OperatorCommand::arm);
  r.at(60);
  EXPECT_EQ(r.read().command, hal::OperatorCommand::none);  // still held: one press
  r.node.set_inputs(panel::kEstopReleased | panel::kEnableHeld, r.clock.now);
  r.at(61);
  EXPECT_EQ(r.read().command, hal::OperatorCommand::none);  // released (seen by a tick)
  r.node.set_inputs(panel::kEstopReleased | panel::kEnableHeld | panel::kArm, r.clock.now);
  r.at(62);
  EXPECT_EQ(r.read().command, hal::OperatorCommand::arm);  // pressed again
  // Disarm and reset in the same instant: disarm first, reset on the next read.
  r.node.set_inputs(panel::kEstopReleased | panel::kDisarm | panel::kReset, r.clock.now);
  r.at(63);
  const hal::OperatorInputs a = r.read();
  EXPECT_EQ(a.command, hal::OperatorCommand::disarm);
  EXPECT_FALSE(a.enable_held);
  EXPECT_EQ(r.read().command, hal::OperatorCommand::reset);
  EXPECT_EQ(r.read().command, hal::OperatorCommand::none);
}

TEST(InputNode, EstopIsALevelAndASilentNodeIsLost) {
  Rig r;
  r.at(1);
  r.start_node();
  r.at(2);
  r.node.set_inputs(panel::kEnableHeld, r.clock.now);  // the NC contact opened
  r.at(3);
  EXPECT_TRUE(r.read().estop);
  EXPECT_TRUE(r.read().estop);
  r.node.set_inputs(panel::kEstopReleased | panel::kEnableHeld, r.clock.now);
  r.at(4);
  EXPECT_FALSE(r.read().estop);
  // The node goes silent (no more heartbeat or TPDO): within the 200 ms timeout still fine,
  // then lost.
  r.clock.now = 150 * kMs;
  hal::Status st{};
  EXPECT_FALSE(r.read(&st).estop);
  r.clock.now = 260 * kMs;
  EXPECT_TRUE(r.read(&st).estop);
  EXPECT_EQ(st, hal::Status::failed);
  EXPECT_FALSE(r.read().enable_held);
}

}  // namespace tandem::canopen
