#pragma once
// Mapping of SocketCAN error frames (<linux/can/error.h>) onto the CAN HAL's bus state. A plain
// function of (frame, current state) so that it is fuzzed and unit-tested without a kernel.
#include <cstdint>

#include "hal/can_bus.hpp"

namespace tandem::socketcan {

// Bits of the error class in can_id (values from <linux/can/error.h>, repeated here so that the
// mapping compiles on hosts and targets without CAN headers).
inline constexpr std::uint32_t kErrTxTimeout = 0x001;
inline constexpr std::uint32_t kErrLostArb = 0x002;
inline constexpr std::uint32_t kErrCtrl = 0x004;
inline constexpr std::uint32_t kErrProt = 0x008;
inline constexpr std::uint32_t kErrTrx = 0x010;
inline constexpr std::uint32_t kErrAck = 0x020;
inline constexpr std::uint32_t kErrBusOff = 0x040;
inline constexpr std::uint32_t kErrBusError = 0x080;
inline constexpr std::uint32_t kErrRestarted = 0x100;
inline constexpr std::uint32_t kErrMask = 0x1FFFFFFFU;
// data[1] when kErrCtrl is set.
inline constexpr std::uint8_t kCtrlRxOverflow = 0x01;
inline constexpr std::uint8_t kCtrlTxOverflow = 0x02;
inline constexpr std::uint8_t kCtrlRxWarning = 0x04;
inline constexpr std::uint8_t kCtrlTxWarning = 0x08;
inline constexpr std::uint8_t kCtrlRxPassive = 0x10;
inline constexpr std::uint8_t kCtrlTxPassive = 0x20;
inline constexpr std::uint8_t kCtrlActive = 0x40;

struct ErrorFrameEffect {
  bool valid = false;        // the frame is an error frame with a DLC of 8 (kernel format)
  hal::BusState state{};     // the state after the frame
  bool restarted = false;    // the controller reported a restart after bus-off
  bool rx_overflow = false;  // controller receive buffer overflow (frames were lost)
  bool tx_timeout = false;
  bool protocol = false;     // protocol violation / transceiver / missing ACK / bus error
};

// `current` is the state before the frame. A frame without kErrFlag or with a DLC other than 8
// is reported as invalid and leaves the state unchanged. Precedence, most severe first:
// bus-off > restarted > passive > warning > back-to-active; a `down` interface stays down
// (only the link check brings it back).
ErrorFrameEffect map_error_frame(const hal::CanFrame& f, hal::BusState current);

// Short readable name of the error classes set in an error frame's id, e.g. "bus-off|ctrl".
// Writes into `buf` (always NUL-terminated), returns buf.
const char* describe_error_classes(std::uint32_t can_id, char* buf, std::uint32_t size);

}  // namespace tandem::socketcan
