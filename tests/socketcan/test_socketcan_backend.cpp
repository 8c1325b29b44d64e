// Host test: the socketcan backend built from config/vcan.yaml reports a missing CAN stack or
// interface as one message naming the config file, the key and the interface.
#include "app/socketcan_backend.hpp"

#include <gtest/gtest.h>

#include "app/config.hpp"

namespace tandem::app {
namespace {

TEST(SocketCanBackend, VcanConfigLoadsAndOpenFailureNamesFileKeyAndInterface) {
  ConfigResult r = load_config_file("config/vcan.yaml");
  ASSERT_TRUE(r.ok()) << (r.errors.empty() ? "" : r.errors.front());
  EXPECT_EQ(r.config.backend, Backend::socketcan);
  EXPECT_EQ(r.config.can.interface, "vcan0");
  r.config.can.interface = "tandemnone1";
  std::string error;
  auto b = make_socketcan_backend(r.config, true, error);
  if (b) GTEST_SKIP() << "this host has CAN and an interface tandemnone1";
  EXPECT_NE(error.find("config/vcan.yaml"), std::string::npos) << error;
  EXPECT_NE(error.find("'can.interface'"), std::string::npos) << error;
  EXPECT_NE(error.find("tandemnone1"), std::string::npos) << error;
}

}  // namespace
}  // namespace tandem::app
