#include "hal/socketcan/error_frame.hpp"

namespace tandem::socketcan {

using hal::BusState;

ErrorFrameEffect map_error_frame(const hal::CanFrame& f, BusState current) {
  ErrorFrameEffect e;
  e.state = current;
  if ((f.id & hal::CanFrame::kErrFlag) == 0 || f.len != 8) return e;
  e.valid = true;
  const std::uint32_t cls = f.id & kErrMask;
  const std::uint8_t ctrl = (cls & kErrCtrl) != 0 ? f.data[1] : 0;
  e.rx_overflow = (ctrl & kCtrlRxOverflow) != 0;
  e.tx_timeout = (cls & kErrTxTimeout) != 0;
  e.protocol = (cls & (kErrProt | kErrTrx | kErrAck | kErrBusError)) != 0;
  e.restarted = (cls & kErrRestarted) != 0;
  // Down is about the link, not the controller: error frames cannot revive it.
  if (current == BusState::down) return e;
  if ((cls & kErrBusOff) != 0) {
    e.state = BusState::bus_off;
  } else if (e.restarted) {
    e.state = BusState::error_active;
  } else if ((ctrl & (kCtrlRxPassive | kCtrlTxPassive)) != 0) {
    e.state = BusState::error_passive;
  } else if ((ctrl & (kCtrlRxWarning | kCtrlTxWarning)) != 0) {
    e.state = BusState::error_warning;
  } else if ((ctrl & kCtrlActive) != 0) {
    e.state = BusState::error_active;
  }
  // Without a restart a bus-off controller stays off whatever else a frame says.
  if (current == BusState::bus_off && !e.restarted && (cls & kErrBusOff) == 0) {
    e.state = BusState::bus_off;
  }
  return e;
}

const char* describe_error_classes(std::uint32_t can_id, char* buf, std::uint32_t size) {
  static constexpr struct {
    std::uint32_t bit;
    const char* name;
  } kNames[] = {{kErrTxTimeout, "tx-timeout"}, {kErrLostArb, "lost-arbitration"},
                {kErrCtrl, "ctrl"},          {kErrProt, "protocol"},
                {kErrTrx, "transceiver"},     {kErrAck, "no-ack"},
                {kErrBusOff, "bus-off"},      {kErrBusError, "bus-error"},
                {kErrRestarted, "restarted"}};
  if (size == 0) return buf;
  std::uint32_t n = 0;
  buf[0] = '\0';
  for (const auto& k : kNames) {
    if ((can_id & k.bit) == 0) continue;
    if (n != 0 && n + 1 < size) buf[n++] = '|';
    for (const char* p = k.name; *p != '\0' && n + 1 < size; ++p) buf[n++] = *p;
  }
  if (n == 0) {
    for (const char* p = "none"; *p != '\0' && n + 1 < size; ++p) buf[n++] = *p;
  }
  buf[n] = '\0';
  return buf;
}

}  // namespace tandem::socketcan
