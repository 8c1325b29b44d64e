#pragma once
#include <array>
#include <cstdint>

#include "hal/drive_status.hpp"
#include "hal/status.hpp"

namespace tandem::hal {

inline constexpr int kWheels = 4;  // front-left, front-right, rear-left, rear-right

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
