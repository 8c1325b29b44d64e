#pragma once
#include <cstdint>

namespace tandem::hal {

// Classic CAN frame, layout-compatible in meaning with Linux `struct can_frame` (the SocketCAN
// backend converts); the flags use the same bit positions as <linux/can.h>.
struct CanFrame {
  static constexpr std::uint32_t kEffFlag = 0x80000000U;  // extended 29-bit id
  static constexpr std::uint32_t kRtrFlag = 0x40000000U;  // remote transmission request
  static constexpr std::uint32_t kErrFlag = 0x20000000U;  // error frame (SocketCAN)
  std::uint32_t id = 0;  // 11-bit id plus flags
  std::uint8_t len = 0;  // 0..8
  std::uint8_t data[8] = {};
  std::int64_t stamp_ns = 0;  // receive time (HAL clock or kernel timestamp); 0 when sending
};

enum class BusState : std::uint8_t { error_active, error_warning, error_passive, bus_off, down };

constexpr const char* to_string(BusState s) {
  switch (s) {
    case BusState::error_active: return "error_active";
    case BusState::error_warning: return "error_warning";
    case BusState::error_passive: return "error_passive";
    case BusState::bus_off: return "bus_off";
    case BusState::down: return "down";
  }
  return "unknown";
}

struct BusCounters {
  std::uint64_t tx_frames = 0;
  std::uint64_t rx_frames = 0;
  std::uint64_t tx_dropped = 0;     // given up after bounded retry
  std::uint64_t tx_queue_full = 0;  // times the queue was full (ENOBUFS/EAGAIN)
  std::uint64_t rx_dropped = 0;     // receive overflow
  std::uint64_t error_frames = 0;
  std::uint64_t error_budget_hits = 0;  // receive() calls that stopped at the error-frame budget
};

enum class SendResult : std::uint8_t { sent, queue_full, bus_off, failed };

// Non-blocking by contract: neither call ever waits.
class CanBus {
 public:
  virtual ~CanBus() = default;
  virtual SendResult send(const CanFrame& frame) = 0;
  // Returns true and fills `out` when a frame was pending, false when the queue is empty.
  virtual bool receive(CanFrame& out) = 0;
  virtual BusState state() const = 0;
  virtual BusCounters counters() const = 0;
};

}  // namespace tandem::hal
