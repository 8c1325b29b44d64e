#include "app/watchdog.hpp"

#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <limits>

namespace tandem::app {

const char* to_string(WatchdogPhase p) {
  switch (p) {
    case WatchdogPhase::idle:
      return "idle";
    case WatchdogPhase::startup:
      return "startup";
    case WatchdogPhase::loop:
      return "loop";
    case WatchdogPhase::shutdown:
      return "shutdown";
  }
  return "?";
}

std::int64_t WatchdogLogic::deadline_ns(WatchdogPhase phase, std::int64_t entered_ns,
                                        std::int64_t last_tick_end_ns) const {
  switch (phase) {
    case WatchdogPhase::idle:
      break;
    case WatchdogPhase::startup:
      return entered_ns + t_.startup_ns;
    case WatchdogPhase::loop:
      return std::max(entered_ns, last_tick_end_ns) + t_.loop_ns;
    case WatchdogPhase::shutdown:
      return entered_ns + t_.shutdown_ns;
  }
  return std::numeric_limits<std::int64_t>::max();
}

Watchdog::Watchdog(const std::atomic<std::int64_t>& last_tick_end_ns, hal::Clock& wall_clock,
                   const WatchdogTimeouts& timeouts, std::int64_t stop_retry_ns,
                   EmergencyStop* estop)
    : last_tick_end_ns_(last_tick_end_ns),
      clock_(wall_clock),
      logic_(timeouts),
      stop_retry_ns_(stop_retry_ns),
      estop_(estop) {}

Watchdog::~Watchdog() { stop(); }

void Watchdog::start(WatchdogPhase phase, int fifo_priority, int avoid_cpu) {
  if (thread_.joinable()) return;
  fifo_priority_ = fifo_priority;
  avoid_cpu_ = avoid_cpu;
  stop_.store(false, std::memory_order_release);
  enter(phase);
  thread_ = std::thread([this] { run(); });
}

void Watchdog::enter(WatchdogPhase phase) {
  // Entered time first: the thread reads the phase, then the time that belongs to it.
  {
    std::lock_guard<std::mutex> lock(mutex_);
    entered_ns_.store(clock_.now_ns(), std::memory_order_release);
    phase_.store(static_cast<int>(phase), std::memory_order_release);
  }
  wake_.notify_all();
}

void Watchdog::sleep_until(std::int64_t wall_ns) {
  std::unique_lock<std::mutex> lock(mutex_);
  const int phase = phase_.load();
  const std::int64_t entered = entered_ns_.load();
  const std::int64_t wait_ns = wall_ns - clock_.now_ns();
  if (wait_ns <= 0 || stop_.load()) return;
  wake_.wait_for(lock, std::chrono::nanoseconds(wait_ns), [&] {
    return stop_.load() || phase_.load() != phase || entered_ns_.load() != entered;
  });
}

void Watchdog::stop() {
  if (!thread_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_.store(true, std::memory_order_release);
  }
  wake_.notify_all();
  thread_.join();
  phase_.store(static_cast<int>(WatchdogPhase::idle));
}

void Watchdog::trip(WatchdogPhase phase) {
  trip_phase_.store(static_cast<int>(phase));
  tripped_.store(true, std::memory_order_release);
  int whole = 0;
  // Not cut short by stop(): the rounds are the point (at most kMaxRounds x stop_retry_ns).
  while (estop_ != nullptr && whole < kConfirmRounds && stop_rounds_.load() < kMaxRounds) {
    const int failed = estop_->engage();
    stop_rounds_.fetch_add(1);
    stop_failed_frames_.fetch_add(failed);
    if (failed == 0) ++whole;
    if (whole < kConfirmRounds) clock_.sleep_until_ns(clock_.now_ns() + stop_retry_ns_);
  }
}

void Watchdog::run() {
  // Best effort: the loop already reported whether real-time scheduling is available.
  if (fifo_priority_ > 0) {
    sched_param sp{};
    sp.sched_priority = fifo_priority_;
    pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
  }
  // Not the loop's pinned CPU (this thread was started from the loop's thread and inherited it).
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  for (int c = 0; c < CPU_SETSIZE; ++c) CPU_SET(static_cast<unsigned>(c), &allowed);
  if (avoid_cpu_ >= 0 && avoid_cpu_ < CPU_SETSIZE && sysconf(_SC_NPROCESSORS_ONLN) > 1) {
    CPU_CLR(static_cast<unsigned>(avoid_cpu_), &allowed);
  }
  pthread_setaffinity_np(pthread_self(), sizeof allowed, &allowed);
  while (!stop_.load(std::memory_order_acquire)) {
    const auto phase = static_cast<WatchdogPhase>(phase_.load(std::memory_order_acquire));
    const std::int64_t entered = entered_ns_.load(std::memory_order_acquire);
    const std::int64_t deadline =
        logic_.deadline_ns(phase, entered, last_tick_end_ns_.load(std::memory_order_acquire));
    const std::int64_t now = clock_.now_ns();
    if (!tripped() && now > deadline) {
      trip(phase);
      continue;
    }
    // After a trip there is nothing left to decide: asleep until stopped.
    constexpr std::int64_t kFar = std::numeric_limits<std::int64_t>::max() / 2;  // no overflow
    sleep_until(tripped() ? kFar : std::min(deadline, kFar) + 1);
    wakeups_.fetch_add(1, std::memory_order_relaxed);
  }
}

}  // namespace tandem::app
