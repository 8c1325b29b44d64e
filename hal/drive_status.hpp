#pragma once
// A CiA 402 drive's state as the master reports it: the wheels' and, on CAN, the arm joints'.
#include <cstdint>

namespace tandem::hal {

// CiA 402 power states as decoded from the statusword.
enum class DriveState : std::uint8_t {
  not_ready_to_switch_on,
  switch_on_disabled,
  ready_to_switch_on,
  switched_on,
  operation_enabled,
  quick_stop_active,
  fault_reaction_active,
  fault,
  unknown,  // statusword pattern not in CiA 402 table, or no TPDO received yet
};

struct DriveStatus {
  DriveState state = DriveState::unknown;
  std::uint16_t statusword = 0;
  bool heartbeat_ok = false;    // heartbeat received within the consumer time
  bool emcy_pending = false;    // an EMCY other than "error reset / no error" was received
  std::uint16_t emcy_code = 0;  // last EMCY error code (0x0000 = none)
  std::uint8_t error_register = 0;
  std::int64_t last_tpdo_ns = 0;  // when the last TPDO arrived (HAL clock)
};

}  // namespace tandem::hal
