#pragma once
#include <cstdint>

#include "hal/clock.hpp"

namespace tandem::app {

// The real clock: CLOCK_MONOTONIC, absolute sleeps with clock_nanosleep(TIMER_ABSTIME) so a
// period never accumulates the error of the previous one.
class PosixClock final : public hal::Clock {
 public:
  std::int64_t now_ns() const override;
  void sleep_until_ns(std::int64_t deadline_ns) override;
};

}  // namespace tandem::app
