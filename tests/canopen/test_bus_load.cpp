#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "hal/canopen/bus_load.hpp"

namespace tandem::canopen {
namespace {

TEST(BusLoad, WorstCaseFrameLengthsAreTheClassicOnes) {
  // 55 bits for an empty frame and 135 for eight bytes are the textbook worst cases.
  EXPECT_EQ(worst_case_frame_bits(0), 55);
  EXPECT_EQ(worst_case_frame_bits(1), 65);
  EXPECT_EQ(worst_case_frame_bits(4), 95);
  EXPECT_EQ(worst_case_frame_bits(6), 115);
  EXPECT_EQ(worst_case_frame_bits(8), 135);
}

TEST(BusLoad, WheelBusAtTheShippedSettings) {
  MasterConfig c;  // 4 drives, 5 ms SYNC, 10 ms heartbeats both ways
  const BusLoad l = wheel_bus_load(c, 1e6, 0.0);
  // Per second: SYNC 200 x 55, RPDO1 + TPDO1 800 x 115 each, TPDO2 800 x 95,
  // drive heartbeats 400 x 65, master heartbeat 100 x 65.
  EXPECT_DOUBLE_EQ(l.frames_per_s, 200 + 800 + 800 + 800 + 400 + 100);
  EXPECT_DOUBLE_EQ(l.bits_per_s, 200 * 55 + 2 * 800 * 115 + 800 * 95 + 400 * 65 + 100 * 65);
  EXPECT_NEAR(l.share, 0.3035, 1e-12);
  EXPECT_EQ(l.stream_count, 6);
  EXPECT_LT(l.share, kMaxBusLoadShare);
  // The same traffic on a 250 kbit/s bus is far beyond what a bus can carry.
  EXPECT_GT(wheel_bus_load(c, 250e3, 0.0).share, 1.0);
}

TEST(BusLoad, ThePanelAndFasterCyclesAdd) {
  MasterConfig c;
  const double base = wheel_bus_load(c, 1e6, 0.0).bits_per_s;
  EXPECT_DOUBLE_EQ(wheel_bus_load(c, 1e6, 0.05).bits_per_s, base + 2 * 20 * 65);
  c.sync_period_ns = 2'500'000;  // 400 Hz: the cyclic part doubles, the heartbeats stay
  EXPECT_DOUBLE_EQ(wheel_bus_load(c, 1e6, 0.0).bits_per_s,
                   base + 200 * 55 + 2 * 800 * 115 + 800 * 95);
  c.drive_heartbeat_ms = 0;  // no heartbeat produced: no stream
  c.master_heartbeat_ms = 0;
  EXPECT_EQ(wheel_bus_load(c, 1e6, 0.0).stream_count, 4);
}

TEST(BusLoad, OneArmFillsHalfABusTwoArmsNeedTwo) {
  // Per second at 200 Hz: SYNC 200 x 55, RPDO1 (torque: 4 bytes) 1400 x 95, TPDO1 and TPDO2
  // 1400 x 115 each, heartbeats 700 x 65 and 100 x 65.
  const BusLoad arm = joint_bus_load(7, JointMode::torque, 5'000'000, 10, 10, 1e6);
  EXPECT_DOUBLE_EQ(arm.bits_per_s, 200 * 55 + 1400 * 95 + 2 * 1400 * 115 + 700 * 65 + 100 * 65);
  EXPECT_NEAR(arm.share, 0.518, 1e-12);
  EXPECT_LT(arm.share, kMaxBusLoadShare);
  // Position mode sends 6 bytes instead of 4 per joint.
  EXPECT_DOUBLE_EQ(joint_bus_load(7, JointMode::position, 5'000'000, 10, 10, 1e6).bits_per_s,
                   arm.bits_per_s + 1400 * (115 - 95));
  EXPECT_GT(joint_bus_load(14, JointMode::torque, 5'000'000, 10, 10, 1e6).share, kMaxBusLoadShare);
}

TEST(BusLoad, BadStreamsAreRefusedAndLeaveTheSums) {
  BusLoad l;
  l.bitrate_bps = 1e6;
  EXPECT_FALSE(add_stream(l, {"too long", 9, 1, 0.01}));
  EXPECT_FALSE(add_stream(l, {"negative", -1, 1, 0.01}));
  EXPECT_FALSE(add_stream(l, {"no period", 1, 1, 0.0}));
  EXPECT_FALSE(add_stream(l, {"nan", 1, 1, std::numeric_limits<double>::quiet_NaN()}));
  EXPECT_FALSE(add_stream(l, {"count", 1, -2, 0.01}));
  EXPECT_EQ(l.stream_count, 0);
  EXPECT_EQ(l.bits_per_s, 0.0);
  for (int i = 0; i < kMaxStreams; ++i) EXPECT_TRUE(add_stream(l, {"x", 0, 1, 1.0}));
  EXPECT_FALSE(add_stream(l, {"one too many", 0, 1, 1.0}));
  EXPECT_DOUBLE_EQ(l.bits_per_s, kMaxStreams * 55.0);
  EXPECT_DOUBLE_EQ(l.share, kMaxStreams * 55.0 / 1e6);
}

}  // namespace
}  // namespace tandem::canopen
