// The intent terms' config sections (the arms' lift, the energy tank) and that the robot and the
// bench run the control law the closed-loop tests validate (config/sim.yaml).
#include <gtest/gtest.h>

#include <fstream>
#include <string>
#include <vector>

#include "app/config.hpp"
#include "config_fixture.hpp"

using tandem::app::load_config_file;
using tandem::app::load_config_string;
using tandem::app::testing::only_error;

// The arms' lift (control.lift): on in the simulation, off on the robot and the bench until the
// carried share is measured there; its values read and its fields checked, the share named.
TEST(Config, ArmLiftIsReadAndValidated) {
  for (const char* path : {"config/sim.yaml", "config/vcan.yaml", "config/robot.yaml"}) {
    const auto r = load_config_file(path);
    for (const auto& e : r.errors) ADD_FAILURE() << e;
    EXPECT_EQ(r.config.control.lift.enabled, std::string(path) == "config/sim.yaml") << path;
  }
  const auto r = load_config_string(
      "control:\n  lift:\n    enabled: true\n    gain: 0.5\n    carried_force_n: 12\n"
      "    force_time_s: 0.2\n    deflection_band_m: 0.04\n    max_lift_m: 0.25\n",
      "t.yaml");
  ASSERT_TRUE(r.ok()) << r.errors[0];
  const tandem::ctrl::ArmLiftConfig& l = r.config.control.lift;
  EXPECT_TRUE(l.enabled);
  EXPECT_DOUBLE_EQ(l.gain, 0.5);
  EXPECT_DOUBLE_EQ(l.carried_force_n, 12.0);
  EXPECT_DOUBLE_EQ(l.force_time_s, 0.2);
  EXPECT_DOUBLE_EQ(l.deflection_band_m, 0.04);
  EXPECT_DOUBLE_EQ(l.max_lift_m, 0.25);
  // Shared fields come from their own keys, not twice from the file.
  EXPECT_EQ(l.stiffness_nm_per_rad, r.config.control.stiffness_nm_per_rad);
  EXPECT_DOUBLE_EQ(l.joint_margin_rad, r.config.safety.joint_position_margin_rad);
  const std::string m = "control:\n  lift:\n";
  std::string e = only_error(m + "    enabled: true\n    carried_force_n: 0\n");
  EXPECT_NE(e.find("control.lift.carried_force_n: expected > 0 with lift.enabled"),
            std::string::npos)
      << e;
  e = only_error(m + "    gain: 3\n");
  EXPECT_NE(e.find("t.yaml:3: 'control.lift.gain': expected a number in [0, 1], got \"3\""),
            std::string::npos)
      << e;
  e = only_error(m + "    carried_n: 2\n");
  EXPECT_NE(e.find("unknown key 'control.lift.carried_n'"), std::string::npos) << e;
}

// The energy tank of the intent term (control.tank): on in every shipped config, its values
// read, its fields checked alone and together (initial_j <= max_j, named in the message).
TEST(Config, EnergyTankIsOnInEveryShippedConfigAndValidated) {
  for (const char* path : {"config/sim.yaml", "config/vcan.yaml", "config/robot.yaml"}) {
    const auto r = load_config_file(path);
    for (const auto& e : r.errors) ADD_FAILURE() << e;
    EXPECT_TRUE(r.config.control.tank.enabled) << path;
  }
  const auto r = load_config_string(
      "control:\n  tank:\n    enabled: false\n    initial_j: 0.5\n    max_j: 3\n"
      "    harvest_fraction: 0.25\n",
      "t.yaml");
  ASSERT_TRUE(r.ok()) << r.errors[0];
  const tandem::ctrl::EnergyTankConfig& t = r.config.control.tank;
  EXPECT_FALSE(t.enabled);
  EXPECT_DOUBLE_EQ(t.initial_j, 0.5);
  EXPECT_DOUBLE_EQ(t.max_j, 3.0);
  EXPECT_DOUBLE_EQ(t.harvest_fraction, 0.25);
  const std::string m = "control:\n  tank:\n";
  std::string e = only_error(m + "    harvest_fraction: 2\n");
  EXPECT_NE(
      e.find("t.yaml:3: 'control.tank.harvest_fraction': expected a number in [0, 1], got \"2\""),
      std::string::npos)
      << e;
  e = only_error(m + "    initial_j: 5\n    max_j: 2\n");
  EXPECT_NE(e.find("control.tank.initial_j: expected a number in [0, max_j]"), std::string::npos)
      << e;
  e = only_error(m + "    size_j: 2\n");
  EXPECT_NE(e.find("unknown key 'control.tank.size_j' (expected one of: enabled, initial_j, max_j, "
                   "harvest_fraction)"),
            std::string::npos)
      << e;
}

namespace {

// The `name:` block of a YAML file as "key: value" lines, comments and blank lines dropped.
std::vector<std::string> yaml_block(const std::string& path, const std::string& name) {
  std::ifstream in(path);
  std::vector<std::string> out;
  std::string line;
  bool inside = false;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] != ' ' && line[0] != '#') inside = line == name + ":";
    if (!inside || line == name + ":") continue;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    while (!line.empty() && line.back() == ' ') line.pop_back();
    if (!line.empty()) out.push_back(line);
  }
  return out;
}

}  // namespace

// The robot and the bench run the control law and limits the closed-loop tests validate
// (config/sim.yaml). They once drifted apart: robot.yaml and vcan.yaml kept ff_gain 1.0 (the
// undamped integrator sim.yaml's comment describes), max_accel 1.5 and a 15 rad/s wheel limit
// after sim.yaml was retuned, and only the HIL's lateral_left task in intent mode showed it
// (0.23 m/s rms base velocity error; the lockstep run with robot.yaml's values: 0.224).
TEST(Config, TheShippedConfigsRunTheControlLawTheClosedLoopTestsValidate) {
  for (const char* block : {"control", "safety"}) {
    const std::vector<std::string> sim = yaml_block("config/sim.yaml", block);
    ASSERT_GT(sim.size(), 10u) << block;
    for (const char* path : {"config/robot.yaml", "config/vcan.yaml"}) {
      std::vector<std::string> other = yaml_block(path, block);
      // The one bench difference: vcan.yaml's simulated arms hold no table, so no grip span.
      if (std::string(path) == "config/vcan.yaml") {
        for (auto& l : other) {
          if (l == "  max_grip_span_change_m: 0") l = "  max_grip_span_change_m: 0.01";
        }
      }
      // The arms' lift carries a share that is the table's and the robot's, not the law's: off on
      // the robot and the bench until it is measured there (same law and settings otherwise).
      for (std::size_t i = 1; i < other.size(); ++i) {
        if (other[i - 1] == "  lift:" && other[i] == "    enabled: false")
          other[i] = "    enabled: true";
      }
      EXPECT_EQ(other, sim) << path << " '" << block << "' differs from config/sim.yaml's";
    }
  }
}
