// Runs on any host. Where the kernel has no CAN (the build machines) open() must fail cleanly
// with the interface and errno text; where it has CAN but no such interface, likewise.
#include "hal/socketcan/socketcan_bus.hpp"

#include <gtest/gtest.h>

#include "hal/canopen/rx_ids.hpp"

namespace tandem::socketcan {
namespace {

TEST(SocketCanBus, OpenFailureNamesInterfaceAndErrno) {
  SocketCanOptions o;
  o.interface = "tandemnone0";
  std::string error;
  auto bus = SocketCanBus::open(o, error);
  ASSERT_EQ(bus, nullptr);
  EXPECT_NE(error.find("tandemnone0"), std::string::npos) << error;
  EXPECT_NE(error.find("errno"), std::string::npos) << error;
}

TEST(SocketCanBus, BadOptionsAreRejectedBeforeAnySyscall) {
  std::string error;
  SocketCanOptions o;
  o.interface = "";
  EXPECT_EQ(SocketCanBus::open(o, error), nullptr);
  EXPECT_NE(error.find("interface name"), std::string::npos) << error;
  o.interface = "vcan0";
  o.rx_ids = {0x181, 0x900};
  EXPECT_EQ(SocketCanBus::open(o, error), nullptr);
  EXPECT_NE(error.find("2304"), std::string::npos) << error;
  o.rx_ids = {};
  o.send_retries = -1;
  EXPECT_EQ(SocketCanBus::open(o, error), nullptr);
  EXPECT_NE(error.find("send_retries"), std::string::npos) << error;
}

TEST(CanopenIds, FilterListsCoverBothRoles) {
  const auto m = canopen::master_rx_ids({1, 2});
  EXPECT_EQ(m.size(), 10U);
  for (std::uint32_t id : {0x181U, 0x281U, 0x081U, 0x581U, 0x701U, 0x702U}) {
    EXPECT_NE(std::find(m.begin(), m.end(), id), m.end()) << id;
  }
  const auto d = canopen::drive_rx_ids({3}, 0x7F);
  EXPECT_EQ(d, (std::vector<std::uint32_t>{0x000, 0x080, 0x77F, 0x203, 0x603}));
}

}  // namespace
}  // namespace tandem::socketcan
