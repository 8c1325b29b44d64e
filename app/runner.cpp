#include "app/runner.hpp"

namespace tandem::app {

void Runner::run(Periodic& p, const std::atomic<bool>& stop, std::uint64_t max_ticks) {
  std::int64_t deadline = loop_.now_ns() + period_ns_;
  TickTiming t;
  while (!stop.load(std::memory_order_relaxed)) {
    if (warm_up_ns_ > 0 && loop_.now_ns() < deadline - warm_up_ns_) {
      loop_.sleep_until_ns(deadline - warm_up_ns_);
      p.prepare();
    }
    loop_.sleep_until_ns(deadline);
    const std::int64_t woke = loop_.now_ns();
    const std::int64_t wall_start = wall_.now_ns();
    t.deadline_ns = deadline;
    t.wakeup_latency_ns = woke - deadline;
    t.overruns = stats_.overruns;
    p.step(t);
    const std::int64_t wall_end = wall_.now_ns();
    const std::int64_t ended = loop_.now_ns();

    t.last_compute_ns = wall_end - wall_start;
    stats_.compute.record_ns(t.last_compute_ns);
    stats_.wakeup_latency.record_ns(t.wakeup_latency_ns);
    ++stats_.ticks;
    counter_.store(stats_.ticks, std::memory_order_release);
    last_end_ns_.store(wall_end, std::memory_order_release);

    deadline += period_ns_;
    t.skipped_periods = 0;
    if (ended >= deadline) {
      // The deadline is already gone: jump to the first one still ahead.
      const std::int64_t skip = (ended - deadline) / period_ns_ + 1;
      deadline += skip * period_ns_;
      t.skipped_periods = skip;
      ++stats_.overruns;
      stats_.skipped_periods += static_cast<std::uint64_t>(skip);
      if (skip > stats_.max_skipped_periods) stats_.max_skipped_periods = skip;
    }
    ++t.index;
    if (p.finished() || (max_ticks != 0 && stats_.ticks >= max_ticks)) break;
  }
}

}  // namespace tandem::app
