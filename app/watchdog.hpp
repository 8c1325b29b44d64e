#pragma once
#include <atomic>
#include <cstdint>
#include <thread>

#include "hal/clock.hpp"

namespace tandem::app {

// The decision, separated from threads and clocks so tests drive it with made-up times: trips
// once when the tick counter has not moved for longer than timeout_ns.
class WatchdogLogic {
 public:
  explicit WatchdogLogic(std::int64_t timeout_ns) : timeout_ns_(timeout_ns) {}
  // Returns true exactly once: on the observation that first exceeds the timeout.
  bool observe(std::uint64_t tick_count, std::int64_t now_ns);
  bool tripped() const { return tripped_; }
  std::int64_t timeout_ns() const { return timeout_ns_; }

 private:
  std::int64_t timeout_ns_;
  bool started_ = false;
  bool tripped_ = false;
  std::uint64_t last_count_ = 0;
  std::int64_t last_change_ns_ = 0;
};

// What the watchdog does when it trips. It must not depend on the loop (which is stuck):
// e.g. send NMT "stop" / quick-stop straight on the CAN bus. Called from the watchdog thread.
class EmergencyStop {
 public:
  virtual ~EmergencyStop() = default;
  // Returns how many of its frames could not be sent (0: all went out).
  virtual int engage() = 0;
};

// Watches `ticks` from its own thread. The loop increments it after every tick.
class Watchdog {
 public:
  Watchdog(const std::atomic<std::uint64_t>& ticks, hal::Clock& wall_clock,
           std::int64_t timeout_ns, std::int64_t poll_ns, EmergencyStop* estop);
  ~Watchdog();
  Watchdog(const Watchdog&) = delete;
  Watchdog& operator=(const Watchdog&) = delete;

  // fifo_priority > 0: the watchdog thread runs SCHED_FIFO at that priority (above the loop's,
  // so a spinning loop cannot starve it) and on any CPU (not the loop's pinned one).
  void start(int fifo_priority = 0);
  void stop();
  bool tripped() const { return tripped_.load(std::memory_order_acquire); }
  std::uint64_t trips() const { return tripped() ? 1 : 0; }
  // What the loop polls to learn that the watchdog fired (it latches a fault then).
  const std::atomic<bool>& tripped_flag() const { return tripped_; }
  // After a trip the stop is sent in rounds (poll period apart) until kConfirmRounds rounds went
  // out whole, or kMaxRounds: one lost frame on the wire or a full queue does not leave a drive
  // running. What it took is counted here.
  static constexpr int kConfirmRounds = 3;
  static constexpr int kMaxRounds = 50;
  int stop_rounds() const { return stop_rounds_.load(); }
  int stop_failed_frames() const { return stop_failed_frames_.load(); }

 private:
  void run();

  const std::atomic<std::uint64_t>& ticks_;
  hal::Clock& clock_;
  WatchdogLogic logic_;
  std::int64_t poll_ns_;
  EmergencyStop* estop_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> tripped_{false};
  std::atomic<int> stop_rounds_{0}, stop_failed_frames_{0};
  int fifo_priority_ = 0;
};

}  // namespace tandem::app
