// The arm buses of a config (arms.source: can): read, checked and their loads computed as
// check-config reports them.
#include <gtest/gtest.h>

#include <string>

#include "app/arm_config.hpp"
#include "app/config.hpp"

namespace tandem::app {
namespace {

// A socketcan config with both arms on CAN; `arms_extra` is appended inside the arms section.
std::string robot(const std::string& left_if, const std::string& right_if,
                  const std::string& arms_extra = "",
                  const std::string& right_ids = "[21, 22, 23, 24, 25, 26, 27]") {
  return "backend: socketcan\noperator:\n  input: socket\n  socket_path: /tmp/x.sock\n"
         "can:\n  interface: can0\narms:\n  source: can\n" +
         arms_extra + "  left:\n    interface: " + left_if +
         "\n    node_ids: [11, 12, 13, 14, 15, 16, 17]\n  right:\n    interface: " + right_if +
         "\n    node_ids: " + right_ids + "\n";
}

std::string errors_of(const ConfigResult& r) {
  std::string all;
  for (const auto& e : r.errors) all += e + "\n";
  return all;
}

TEST(ArmConfig, OneBusPerArmLoadsAndReportsHalfABusEach) {
  const ConfigResult r = load_config_string(robot("can1", "can2"), "t.yaml");
  ASSERT_TRUE(r.ok()) << errors_of(r);
  EXPECT_EQ(r.config.arms.source, ArmsSource::can);
  const std::vector<ArmBus> buses = arm_buses(r.config);
  ASSERT_EQ(buses.size(), 2u);
  EXPECT_EQ(buses[0].interface, "can1");
  EXPECT_TRUE(buses[0].arm[0] && !buses[0].arm[1]);
  EXPECT_EQ(buses[1].drives, 7);
  // 7 joints at 200 Hz in CST: the bus_load module's own figure for one arm.
  const canopen::BusLoad want =
      canopen::joint_bus_load(7, canopen::JointMode::torque, 5'000'000, 10, 10, 1e6);
  EXPECT_DOUBLE_EQ(buses[1].load.share, want.share);
  EXPECT_GT(buses[1].load.share, 0.4);
  EXPECT_LT(buses[1].load.share, canopen::kMaxBusLoadShare);
}

TEST(ArmConfig, BothArmsOnOneMegabitBusIsRefusedAsOverloaded) {
  const ConfigResult r = load_config_string(robot("can1", "can1"), "t.yaml");
  ASSERT_EQ(r.errors.size(), 1u) << errors_of(r);
  EXPECT_NE(r.errors[0].find("t.yaml: 'arms.bitrate_kbps': 1000 kbit/s: expected an arm bus "
                             "load <= 70 %"),
            std::string::npos)
      << r.errors[0];
  EXPECT_NE(r.errors[0].find("on can1 (14 joint drives"), std::string::npos) << r.errors[0];
}

TEST(ArmConfig, SharedBusNeedsDistinctIdsAndTheWheelBusIsNeverAnArmBus) {
  ConfigResult r =
      load_config_string(robot("can1", "can1", "", "[11, 22, 23, 24, 25, 26, 27]"), "t.yaml");
  EXPECT_NE(errors_of(r).find("'arms.right.node_ids': expected ids unused by arms.left on the "
                              "shared interface can1, got 11 twice"),
            std::string::npos)
      << errors_of(r);
  r = load_config_string(robot("can0", "can2"), "t.yaml");
  ASSERT_EQ(r.errors.size(), 1u) << errors_of(r);
  EXPECT_NE(r.errors[0].find("'arms.left.interface': expected another interface than the wheel "
                             "bus (can.interface can0)"),
            std::string::npos)
      << r.errors[0];
}

TEST(ArmConfig, BadValuesNameTheirKey) {
  ConfigResult r = load_config_string(robot("can1", "can2", "  bitrate_kbps: 300\n"), "t.yaml");
  EXPECT_NE(errors_of(r).find("'arms.bitrate_kbps': expected one of CiA 301's bit rates"),
            std::string::npos)
      << errors_of(r);
  std::string with_polarity = robot("can1", "can2");  // polarity inside arms.left
  with_polarity.insert(with_polarity.find("  right:"), "    polarity: [1, 1, 0.5, 1, 1, 1, 1]\n");
  r = load_config_string(with_polarity, "t.yaml");
  EXPECT_NE(errors_of(r).find("'arms.left.polarity': expected 1 or -1 per joint, got 0.5 for "
                              "joint 2"),
            std::string::npos)
      << errors_of(r);
  r = load_config_string(robot("can1", "can2", "", "[21, 22, 23, 24, 25, 26, 127]"), "t.yaml");
  EXPECT_NE(errors_of(r).find("'arms.right.node_ids': expected node ids other than 127"),
            std::string::npos)
      << errors_of(r);
  r = load_config_string(robot("can1", "can2", "  mode: velocity\n"), "t.yaml");
  EXPECT_NE(errors_of(r).find("'arms.mode': expected one of torque, position"), std::string::npos)
      << errors_of(r);
  r = load_config_string("backend: sim\narms:\n  source: can\n", "t.yaml");
  EXPECT_NE(errors_of(r).find("'arms.source': expected simulated with backend sim"),
            std::string::npos)
      << errors_of(r);
}

TEST(ArmConfig, SimulatedArmsHaveNoBus) {
  const ConfigResult r = load_config_file("config/vcan.yaml");
  ASSERT_TRUE(r.ok()) << errors_of(r);
  EXPECT_EQ(r.config.arms.source, ArmsSource::simulated);
  EXPECT_TRUE(arm_buses(r.config).empty());
}

}  // namespace
}  // namespace tandem::app
