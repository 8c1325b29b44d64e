#pragma once
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>

#include "hal/clock.hpp"

namespace tandem::app {

// The process's life in the watchdog's eyes. Start-up (CAN boot, SDO configuration) and
// shutdown (drives disabled, NMT stop) block in calls that may hang on a bus; each gets a
// budget of its own. The loop is watched tick by tick.
enum class WatchdogPhase : int { idle, startup, loop, shutdown };
const char* to_string(WatchdogPhase p);

struct WatchdogTimeouts {
  std::int64_t startup_ns = 30'000'000'000;
  std::int64_t loop_ns = 15'000'000;  // after the last tick ended
  std::int64_t shutdown_ns = 5'000'000'000;
};

// The decision, without threads or clocks, so tests drive it with made-up times.
class WatchdogLogic {
 public:
  explicit WatchdogLogic(const WatchdogTimeouts& t) : t_(t) {}
  // When the watchdog trips unless there is progress: in the loop, `loop_ns` after the later of
  // the last tick's end and the loop's start; in start-up and shutdown, the phase's budget after
  // it began (progress inside them is not visible). No deadline while idle (INT64_MAX).
  std::int64_t deadline_ns(WatchdogPhase phase, std::int64_t entered_ns,
                           std::int64_t last_tick_end_ns) const;
  const WatchdogTimeouts& timeouts() const { return t_; }

 private:
  WatchdogTimeouts t_;
};

// What the watchdog does when it trips. It must not depend on the loop (which is stuck):
// e.g. send NMT "stop" / quick-stop straight on the CAN bus. Called from the watchdog thread.
class EmergencyStop {
 public:
  virtual ~EmergencyStop() = default;
  // Returns how many of its frames could not be sent (0: all went out).
  virtual int engage() = 0;
};

// Its own thread, asleep until the current deadline (never polling): in a healthy loop it wakes
// about once per loop_ns, finds a newer tick and sleeps again. `last_tick_end_ns` is the wall
// time the loop publishes after every tick (Runner::last_tick_end_ns), on `wall_clock`. The
// loop only stores that atomic; phase changes and stop() (never from the loop) wake the thread
// through a condition variable.
class Watchdog {
 public:
  Watchdog(const std::atomic<std::int64_t>& last_tick_end_ns, hal::Clock& wall_clock,
           const WatchdogTimeouts& timeouts, std::int64_t stop_retry_ns, EmergencyStop* estop);
  ~Watchdog();
  Watchdog(const Watchdog&) = delete;
  Watchdog& operator=(const Watchdog&) = delete;

  // Starts the thread in `phase`. fifo_priority > 0: SCHED_FIFO at that priority, so a loop
  // spinning at its own priority cannot starve it. avoid_cpu >= 0 (the loop's pinned CPU): the
  // thread runs on every other CPU, so its wake-ups never preempt the loop (on a one-CPU
  // machine it stays allowed everywhere).
  void start(WatchdogPhase phase, int fifo_priority = 0, int avoid_cpu = -1);
  // Moves to the next phase; its deadline counts from now.
  void enter(WatchdogPhase phase);
  void stop();
  WatchdogPhase phase() const { return static_cast<WatchdogPhase>(phase_.load()); }
  bool tripped() const { return tripped_.load(std::memory_order_acquire); }
  std::uint64_t trips() const { return tripped() ? 1 : 0; }
  // The phase it tripped in (idle when it has not).
  WatchdogPhase trip_phase() const { return static_cast<WatchdogPhase>(trip_phase_.load()); }
  // What the loop polls to learn that the watchdog fired (it latches a fault then).
  const std::atomic<bool>& tripped_flag() const { return tripped_; }
  // After a trip the stop is sent in rounds (stop_retry_ns apart) until kConfirmRounds rounds
  // went out whole, or kMaxRounds: one lost frame on the wire or a full queue does not leave a
  // drive running. What it took is counted here.
  static constexpr int kConfirmRounds = 3;
  static constexpr int kMaxRounds = 50;
  int stop_rounds() const { return stop_rounds_.load(); }
  int stop_failed_frames() const { return stop_failed_frames_.load(); }
  // How often the thread woke (a cost the loop's CPU may pay: measured in docs/timing.md).
  std::uint64_t wakeups() const { return wakeups_.load(std::memory_order_relaxed); }

 private:
  void run();
  void trip(WatchdogPhase phase);
  // Sleeps until `wall_ns` on clock_, or until enter()/stop() wake it.
  void sleep_until(std::int64_t wall_ns);

  const std::atomic<std::int64_t>& last_tick_end_ns_;
  hal::Clock& clock_;
  WatchdogLogic logic_;
  std::int64_t stop_retry_ns_;
  EmergencyStop* estop_;
  std::thread thread_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> tripped_{false};
  std::atomic<int> phase_{0}, trip_phase_{0};
  std::atomic<std::int64_t> entered_ns_{0};
  std::atomic<int> stop_rounds_{0}, stop_failed_frames_{0};
  std::atomic<std::uint64_t> wakeups_{0};
  int fifo_priority_ = 0;
  int avoid_cpu_ = -1;
};

}  // namespace tandem::app
