#pragma once
// Test doubles for the canopen tests: a bus that records what was sent and serves an inbox,
// and a manual clock whose sleep calls a hook (to run an emulated drive in lockstep).
#include <deque>
#include <functional>
#include <vector>

#include "hal/can_bus.hpp"
#include "hal/clock.hpp"

namespace tandem::canopen::testing {

class FakeBus final : public hal::CanBus {
 public:
  hal::SendResult send(const hal::CanFrame& f) override {
    if (refuse) return hal::SendResult::queue_full;
    sent.push_back(f);
    if (peer != nullptr) peer->inbox.push_back(f);
    return hal::SendResult::sent;
  }
  bool receive(hal::CanFrame& out) override {
    if (inbox.empty()) return false;
    out = inbox.front();
    inbox.pop_front();
    return true;
  }
  hal::BusState state() const override { return hal::BusState::error_active; }
  hal::BusCounters counters() const override { return {}; }

  std::vector<hal::CanFrame> take() {
    std::vector<hal::CanFrame> s;
    s.swap(sent);
    return s;
  }

  std::vector<hal::CanFrame> sent;
  std::deque<hal::CanFrame> inbox;
  FakeBus* peer = nullptr;  // when set, every sent frame also lands in peer's inbox
  bool refuse = false;
};

class ManualClock final : public hal::Clock {
 public:
  std::int64_t now_ns() const override { return now; }
  void sleep_until_ns(std::int64_t deadline) override {
    if (deadline <= now) return;
    now = deadline;
    if (on_sleep) on_sleep(now);
  }
  std::int64_t now = 0;
  std::function<void(std::int64_t)> on_sleep;
};

}  // namespace tandem::canopen::testing
