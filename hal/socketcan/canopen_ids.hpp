#pragma once
// The receive filter lists (11-bit COB-IDs) of the two CANopen roles on a SocketCAN bus, from
// the pre-defined connection set in hal/canopen/cia301.hpp (constants only, no link dependency).
#include <cstdint>
#include <vector>

#include "hal/canopen/cia301.hpp"

namespace tandem::socketcan {

// Master: TPDO1/TPDO2, EMCY, SDO responses and heartbeats of each drive.
inline std::vector<std::uint32_t> master_rx_ids(const std::vector<std::uint8_t>& nodes) {
  std::vector<std::uint32_t> ids;
  for (std::uint8_t n : nodes) {
    for (std::uint32_t base : {canopen::kCobTpdo1, canopen::kCobTpdo2, canopen::kCobEmcy,
                               canopen::kCobSdoTx, canopen::kCobHeartbeat}) {
      ids.push_back(base + n);
    }
  }
  return ids;
}

// Drives: NMT, SYNC, their RPDO1 and SDO requests, and the master's heartbeat.
inline std::vector<std::uint32_t> drive_rx_ids(const std::vector<std::uint8_t>& nodes,
                                               std::uint8_t master_node) {
  std::vector<std::uint32_t> ids{canopen::kCobNmt, canopen::kCobSync,
                                 canopen::kCobHeartbeat + master_node};
  for (std::uint8_t n : nodes) {
    ids.push_back(canopen::kCobRpdo1 + n);
    ids.push_back(canopen::kCobSdoRx + n);
  }
  return ids;
}

}  // namespace tandem::socketcan
