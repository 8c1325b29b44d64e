#pragma once
// An allocation-free in-memory bus for the canopen tests: a fixed ring of frames per endpoint,
// so a loop over it can be proven not to allocate (FakeBus uses std::vector / std::deque).
#include <array>
#include <cstddef>

#include "hal/can_bus.hpp"

namespace tandem::canopen::testing {

class RingBus final : public hal::CanBus {
 public:
  static constexpr std::size_t kCapacity = 4096;

  hal::SendResult send(const hal::CanFrame& f) override {
    if (peer == nullptr || !peer->push(f)) return hal::SendResult::queue_full;
    return hal::SendResult::sent;
  }
  bool receive(hal::CanFrame& out) override {
    if (head_ == tail_) return false;
    out = ring_[head_ % kCapacity];
    ++head_;
    return true;
  }
  hal::BusState state() const override { return hal::BusState::error_active; }
  hal::BusCounters counters() const override { return {}; }
  bool push(const hal::CanFrame& f) {
    if (tail_ - head_ >= kCapacity) return false;
    ring_[tail_ % kCapacity] = f;
    ++tail_;
    return true;
  }
  RingBus* peer = nullptr;  // where send() delivers

 private:
  std::array<hal::CanFrame, kCapacity> ring_{};
  std::size_t head_ = 0;
  std::size_t tail_ = 0;
};

}  // namespace tandem::canopen::testing
