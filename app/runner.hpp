#pragma once
#include <atomic>
#include <cstdint>

#include "app/histogram.hpp"
#include "hal/clock.hpp"

namespace tandem::app {

struct TickTiming {
  std::uint64_t index = 0;            // 0, 1, 2, ... ticks actually run
  std::int64_t deadline_ns = 0;       // the period boundary this tick belongs to (loop clock)
  std::int64_t wakeup_latency_ns = 0;
  std::int64_t skipped_periods = 0;   // whole periods skipped after the previous tick overran
  std::uint64_t overruns = 0;         // so far
  std::int64_t last_compute_ns = 0;   // wall time the previous tick took
};

// What the runner calls once per period. Must be real-time safe.
class Periodic {
 public:
  virtual ~Periodic() = default;
  virtual void step(const TickTiming& t) = 0;
  // Asked after every tick; true ends the run (duration reached, safe stop finished ...).
  virtual bool finished() const = 0;
  // With a warm-up: called that long before each deadline, to bring the tick's working set
  // into the cache. Must be real-time safe and change no result.
  virtual void prepare() {}
};

struct RunnerStats {
  std::uint64_t ticks = 0;
  std::uint64_t overruns = 0;          // ticks that ended past the next deadline
  std::uint64_t skipped_periods = 0;   // total whole periods dropped because of them
  std::int64_t max_skipped_periods = 0;
  Histogram wakeup_latency;
  Histogram compute;
};

// Fixed-rate runner with absolute deadlines: next += period, sleep_until(next). A tick that
// ends past the next deadline is an overrun: the runner skips whole periods to the first
// deadline still ahead instead of bursting to catch up. Deadlines come from `loop_clock`
// (simulated in lockstep); compute time is measured on `wall_clock`, which is real time
// even when the loop clock is simulated.
class Runner {
 public:
  // warm_up_ns > 0: wake that long before each deadline for Periodic::prepare(), then sleep on
  // to the deadline (real-time runs; in lockstep it would only split the simulated sleep).
  Runner(hal::Clock& loop_clock, hal::Clock& wall_clock, std::int64_t period_ns,
         std::int64_t warm_up_ns = 0)
      : loop_(loop_clock), wall_(wall_clock), period_ns_(period_ns), warm_up_ns_(warm_up_ns) {}

  // Runs until `stop` is set, p.finished(), or max_ticks ticks (0 = no limit).
  void run(Periodic& p, const std::atomic<bool>& stop, std::uint64_t max_ticks = 0);

  // Incremented after every tick (status line, systemd watchdog).
  const std::atomic<std::uint64_t>& tick_counter() const { return counter_; }
  // Wall-clock time at the end of the last tick (0 before the first): the in-process watchdog
  // sleeps until this plus its timeout.
  const std::atomic<std::int64_t>& last_tick_end_ns() const { return last_end_ns_; }
  const RunnerStats& stats() const { return stats_; }
  std::int64_t period_ns() const { return period_ns_; }

 private:
  hal::Clock& loop_;
  hal::Clock& wall_;
  std::int64_t period_ns_;
  std::int64_t warm_up_ns_;
  std::atomic<std::uint64_t> counter_{0};
  std::atomic<std::int64_t> last_end_ns_{0};
  RunnerStats stats_;
};

}  // namespace tandem::app
