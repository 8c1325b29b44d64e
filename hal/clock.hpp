#pragma once
#include <cstdint>

namespace tandem::hal {

// All time in the firmware comes from here, so a simulated backend can own it (lockstep).
class Clock {
 public:
  virtual ~Clock() = default;
  // Monotonic time since an arbitrary epoch.
  virtual std::int64_t now_ns() const = 0;
  // Block until now_ns() >= deadline_ns (absolute). Returns immediately if already past.
  virtual void sleep_until_ns(std::int64_t deadline_ns) = 0;
};

}  // namespace tandem::hal
