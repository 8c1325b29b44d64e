#include "hal/socketcan/error_frame.hpp"

#include <gtest/gtest.h>

#include <cstring>

namespace tandem::socketcan {
namespace {

using hal::BusState;
using hal::CanFrame;

CanFrame err(std::uint32_t cls, std::uint8_t ctrl = 0) {
  CanFrame f;
  f.id = CanFrame::kErrFlag | cls;
  f.len = 8;
  f.data[1] = ctrl;
  return f;
}

TEST(ErrorFrame, NonErrorOrShortFramesAreInvalidAndChangeNothing) {
  CanFrame data;
  data.id = 0x181;
  data.len = 8;
  EXPECT_FALSE(map_error_frame(data, BusState::error_warning).valid);
  EXPECT_EQ(map_error_frame(data, BusState::error_warning).state, BusState::error_warning);
  CanFrame shortf = err(kErrBusOff);
  shortf.len = 4;
  EXPECT_FALSE(map_error_frame(shortf, BusState::error_active).valid);
  EXPECT_EQ(map_error_frame(shortf, BusState::error_active).state, BusState::error_active);
}

TEST(ErrorFrame, ControllerStatesMapInOrderOfSeverity) {
  EXPECT_EQ(map_error_frame(err(kErrCtrl, kCtrlTxWarning), BusState::error_active).state,
            BusState::error_warning);
  EXPECT_EQ(map_error_frame(err(kErrCtrl, kCtrlRxWarning), BusState::error_active).state,
            BusState::error_warning);
  EXPECT_EQ(map_error_frame(err(kErrCtrl, kCtrlRxPassive | kCtrlTxWarning), BusState::error_active)
                .state,
            BusState::error_passive);
  EXPECT_EQ(map_error_frame(err(kErrBusOff | kErrCtrl, kCtrlTxPassive), BusState::error_active)
                .state,
            BusState::bus_off);
  EXPECT_EQ(map_error_frame(err(kErrCtrl, kCtrlActive), BusState::error_passive).state,
            BusState::error_active);
}

TEST(ErrorFrame, BusOffIsStickyUntilRestart) {
  EXPECT_EQ(map_error_frame(err(kErrCtrl, kCtrlActive), BusState::bus_off).state, BusState::bus_off);
  EXPECT_EQ(map_error_frame(err(kErrProt), BusState::bus_off).state, BusState::bus_off);
  const ErrorFrameEffect r = map_error_frame(err(kErrRestarted), BusState::bus_off);
  EXPECT_TRUE(r.restarted);
  EXPECT_EQ(r.state, BusState::error_active);
}

TEST(ErrorFrame, DownStaysDownAndFlagsAreReported) {
  EXPECT_EQ(map_error_frame(err(kErrRestarted), BusState::down).state, BusState::down);
  const ErrorFrameEffect e = map_error_frame(err(kErrCtrl | kErrAck | kErrTxTimeout, kCtrlRxOverflow),
                                             BusState::error_active);
  EXPECT_TRUE(e.valid);
  EXPECT_TRUE(e.rx_overflow);
  EXPECT_TRUE(e.protocol);
  EXPECT_TRUE(e.tx_timeout);
  EXPECT_EQ(e.state, BusState::error_active);
}

TEST(ErrorFrame, DescribeNamesClassesAndNeverOverflows) {
  char buf[64];
  EXPECT_STREQ(describe_error_classes(kErrBusOff | kErrCtrl, buf, sizeof(buf)), "ctrl|bus-off");
  EXPECT_STREQ(describe_error_classes(0, buf, sizeof(buf)), "none");
  char tiny[5];
  describe_error_classes(0x1FF, tiny, sizeof(tiny));
  EXPECT_EQ(std::strlen(tiny), 4U);
}

}  // namespace
}  // namespace tandem::socketcan
