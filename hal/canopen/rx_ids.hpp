#pragma once
// The receive filter lists (11-bit COB-IDs) of the two CANopen roles, from the pre-defined
// connection set in cia301.hpp: what a bus that filters in the kernel or in hardware (SocketCAN)
// is told to pass. Constants only, no link dependency.
#include <cstdint>
#include <vector>

#include "hal/canopen/cia301.hpp"

namespace tandem::canopen {

// Master: TPDO1/TPDO2, EMCY, SDO responses and heartbeats of each drive.
inline std::vector<std::uint32_t> master_rx_ids(const std::vector<std::uint8_t>& nodes) {
  std::vector<std::uint32_t> ids;
  for (std::uint8_t n : nodes) {
    for (std::uint32_t base : {kCobTpdo1, kCobTpdo2, kCobEmcy,
                               kCobSdoTx, kCobHeartbeat}) {
      ids.push_back(base + n);
    }
  }
  return ids;
}

// Drives: NMT, SYNC, their RPDO1 and SDO requests, and the master's heartbeat.
inline std::vector<std::uint32_t> drive_rx_ids(const std::vector<std::uint8_t>& nodes,
                                               std::uint8_t master_node) {
  std::vector<std::uint32_t> ids{kCobNmt, kCobSync,
                                 kCobHeartbeat + master_node};
  for (std::uint8_t n : nodes) {
    ids.push_back(kCobRpdo1 + n);
    ids.push_back(kCobSdoRx + n);
  }
  return ids;
}

}  // namespace tandem::canopen
