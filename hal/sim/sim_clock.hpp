#pragma once
#include <array>
#include <cstdint>

#include "hal/clock.hpp"

namespace tandem::sim {

// Lockstep clock: simulated time advances only inside sleep_until_ns(), in fixed substeps, and
// every registered listener (world physics, CAN network, drive emulators) is advanced to the
// end of each substep in registration order. A simulated run is therefore as fast as the CPU
// allows and bit-identical for a seed.
class SimClock final : public hal::Clock {
 public:
  class Listener {
   public:
    virtual ~Listener() = default;
    // Called with strictly increasing times; the listener integrates up to now_ns.
    virtual void advance_to(std::int64_t now_ns) = 0;
  };

  static constexpr int kMaxListeners = 16;

  explicit SimClock(std::int64_t substep_ns = 1'000'000, std::int64_t start_ns = 0)
      : substep_ns_(substep_ns), now_ns_(start_ns) {}

  // Set-up only. Returns false when full (a wiring bug, reported by the caller).
  bool add_listener(Listener* l) {
    if (count_ >= kMaxListeners || l == nullptr) return false;
    listeners_[static_cast<std::size_t>(count_++)] = l;
    return true;
  }

  std::int64_t now_ns() const override { return now_ns_; }
  std::int64_t substep_ns() const { return substep_ns_; }

  void sleep_until_ns(std::int64_t deadline_ns) override {
    while (now_ns_ < deadline_ns) {
      const std::int64_t next = now_ns_ + substep_ns_ < deadline_ns ? now_ns_ + substep_ns_
                                                                    : deadline_ns;
      now_ns_ = next;
      for (int i = 0; i < count_; ++i) listeners_[static_cast<std::size_t>(i)]->advance_to(now_ns_);
    }
  }

 private:
  std::int64_t substep_ns_;
  std::int64_t now_ns_;
  std::array<Listener*, kMaxListeners> listeners_{};
  int count_ = 0;
};

}  // namespace tandem::sim
