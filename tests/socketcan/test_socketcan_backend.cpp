// Host test: the socketcan backend built from config/vcan.yaml reports a missing CAN stack or
// interface as one message naming the config file, the key and the interface.
#include <gtest/gtest.h>

#include "app/backend.hpp"
#include "app/backend_registry.hpp"
#include "app/config.hpp"
#include "app/socketcan_backend.hpp"

namespace tandem::app {
namespace {

TEST(SocketCanBackend, RobotConfigLoadsAndOpenFailureNamesFileKeyAndInterface) {
  register_socketcan_backend();
  ConfigResult r = load_config_file("config/robot.yaml");
  ASSERT_TRUE(r.ok()) << (r.errors.empty() ? "" : r.errors.front());
  EXPECT_EQ(r.config.backend, Backend::socketcan);
  EXPECT_EQ(r.config.arms.source, ArmsSource::can);
  r.config.can.interface = "tandemnone1";
  std::string error;
  auto b = make_socketcan_backend(r.config, true, error);
  if (b) GTEST_SKIP() << "this host has CAN and an interface tandemnone1";
  EXPECT_NE(error.find("config/robot.yaml"), std::string::npos) << error;
  EXPECT_NE(error.find("'can.interface'"), std::string::npos) << error;
  EXPECT_NE(error.find("tandemnone1"), std::string::npos) << error;
}

// The production firmware has no simulated arms: config/vcan.yaml (arms.source: simulated) is
// refused when loaded, naming the file, the field and the binary that has them; building the
// backend anyway (a config that skipped the check) fails the same way, before opening a bus.
TEST(ProductionBackends, SimulatedArmsAreRefusedNamingFileFieldAndTandemSim) {
  register_socketcan_backend();
  const ConfigResult r = load_config_file("config/vcan.yaml");
  ASSERT_FALSE(r.ok());
  ASSERT_EQ(r.errors.size(), 1u);
  EXPECT_NE(r.errors[0].find("config/vcan.yaml: 'arms.source': simulated"), std::string::npos)
      << r.errors[0];
  EXPECT_NE(r.errors[0].find("tandem-sim"), std::string::npos) << r.errors[0];
  Config c = r.config;
  std::string error;
  EXPECT_EQ(make_socketcan_backend(c, true, error), nullptr);
  EXPECT_NE(error.find("config/vcan.yaml: 'arms.source': simulated"), std::string::npos) << error;
  EXPECT_EQ(error.find("can.interface"), std::string::npos) << error;
}

// This executable links what the production firmware links (tandem_app) and registers what its
// main() registers: the simulated robot is not there, and a simulation config says where it is.
TEST(ProductionBackends, SimConfigIsRefusedNamingTheBinaryThatHasIt) {
  register_socketcan_backend();
  EXPECT_EQ(find_backend(Backend::sim), nullptr);
  const ConfigResult r = load_config_file("config/sim.yaml");
  ASSERT_FALSE(r.ok());
  ASSERT_EQ(r.errors.size(), 1u);
  EXPECT_NE(r.errors[0].find("config/sim.yaml: 'backend': sim is not in this binary"),
            std::string::npos)
      << r.errors[0];
  EXPECT_NE(r.errors[0].find("tandem-sim"), std::string::npos) << r.errors[0];
  std::string error;
  Config c;
  c.source = "x.yaml";
  c.backend = Backend::sim;
  EXPECT_EQ(make_backend(c, false, error), nullptr);
  EXPECT_NE(error.find("x.yaml: 'backend': sim is not in this binary"), std::string::npos) << error;
}

}  // namespace
}  // namespace tandem::app
