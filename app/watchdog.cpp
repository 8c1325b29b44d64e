#include "app/watchdog.hpp"

#include <pthread.h>
#include <sched.h>

namespace tandem::app {

bool WatchdogLogic::observe(std::uint64_t tick_count, std::int64_t now_ns) {
  if (!started_ || tick_count != last_count_) {
    started_ = true;
    last_count_ = tick_count;
    last_change_ns_ = now_ns;
    return false;
  }
  if (tripped_) return false;
  if (now_ns - last_change_ns_ > timeout_ns_) {
    tripped_ = true;
    return true;
  }
  return false;
}

Watchdog::Watchdog(const std::atomic<std::uint64_t>& ticks, hal::Clock& wall_clock,
                   std::int64_t timeout_ns, std::int64_t poll_ns, EmergencyStop* estop)
    : ticks_(ticks), clock_(wall_clock), logic_(timeout_ns), poll_ns_(poll_ns), estop_(estop) {}

Watchdog::~Watchdog() { stop(); }

void Watchdog::start(int fifo_priority) {
  fifo_priority_ = fifo_priority;
  stop_.store(false, std::memory_order_release);
  thread_ = std::thread([this] { run(); });
}

void Watchdog::stop() {
  if (!thread_.joinable()) return;
  stop_.store(true, std::memory_order_release);
  thread_.join();
}

void Watchdog::run() {
  if (fifo_priority_ > 0) {
    // Best effort: the loop already reported whether real-time scheduling is available.
    sched_param sp{};
    sp.sched_priority = fifo_priority_;
    pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    cpu_set_t all;
    CPU_ZERO(&all);
    for (int c = 0; c < CPU_SETSIZE; ++c) CPU_SET(static_cast<unsigned>(c), &all);
    pthread_setaffinity_np(pthread_self(), sizeof all, &all);
  }
  std::int64_t next = clock_.now_ns();
  while (!stop_.load(std::memory_order_acquire)) {
    if (logic_.observe(ticks_.load(std::memory_order_acquire), clock_.now_ns())) {
      tripped_.store(true, std::memory_order_release);
      int whole = 0;
      while (estop_ != nullptr && whole < kConfirmRounds && stop_rounds_.load() < kMaxRounds) {
        const int failed = estop_->engage();
        stop_rounds_.fetch_add(1);
        stop_failed_frames_.fetch_add(failed);
        if (failed == 0) ++whole;
        if (whole < kConfirmRounds) clock_.sleep_until_ns(clock_.now_ns() + poll_ns_);
      }
    }
    next += poll_ns_;
    clock_.sleep_until_ns(next);
  }
}

}  // namespace tandem::app
