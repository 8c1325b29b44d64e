#pragma once
#include <array>
#include <cstdint>

#include "hal/status.hpp"

namespace tandem::hal {

inline constexpr int kWheels = 4;  // front-left, front-right, rear-left, rear-right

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
  bool heartbeat_ok = false;     // heartbeat received within the consumer time
  bool emcy_pending = false;     // an EMCY other than "error reset / no error" was received
  std::uint16_t emcy_code = 0;   // last EMCY error code (0x0000 = none)
  std::uint8_t error_register = 0;
  std::int64_t last_tpdo_ns = 0;  // when the last TPDO arrived (HAL clock)
};

struct WheelBaseState {
  std::int64_t stamp_ns = 0;
  std::array<double, kWheels> velocity_radps{};
  std::array<double, kWheels> position_rad{};
  std::array<DriveStatus, kWheels> drive{};
};

enum class DriveRequest : std::uint8_t { enable, disable, quick_stop, fault_reset };

struct WheelCommand {
  std::array<double, kWheels> velocity_radps{};
  // Fail-safe default: a command nobody filled in switches the drives off; enabling is always
  // somebody's explicit decision (the safety monitor's, while running).
  DriveRequest request = DriveRequest::disable;
};

// The base: four velocity drives. The CANopen backend (hal/canopen) implements this over any
// CanBus: read() drains and decodes what the drives sent since the last tick, write() sends
// this tick's set-points (RPDO) and SYNC. Neither blocks; start-up (NMT, SDO) is the backend's
// own blocking step before the loop starts.
class WheelBase {
 public:
  virtual ~WheelBase() = default;
  virtual Status read(WheelBaseState& out) = 0;
  virtual Status write(const WheelCommand& cmd) = 0;
};

}  // namespace tandem::hal
