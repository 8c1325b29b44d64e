#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "app/posix_clock.hpp"
#include "app/watchdog.hpp"

using tandem::app::Watchdog;
using tandem::app::WatchdogLogic;
using tandem::app::WatchdogPhase;
using tandem::app::WatchdogTimeouts;

namespace {
constexpr std::int64_t kPeriod = 5'000'000;
constexpr std::int64_t kMs = 1'000'000;

WatchdogTimeouts timeouts(std::int64_t loop_ns, std::int64_t startup_ns = 30'000 * kMs,
                          std::int64_t shutdown_ns = 5'000 * kMs) {
  WatchdogTimeouts t;
  t.loop_ns = loop_ns;
  t.startup_ns = startup_ns;
  t.shutdown_ns = shutdown_ns;
  return t;
}

struct CountingStop final : tandem::app::EmergencyStop {
  std::atomic<int> engaged{0};
  int fail_first = 0;  // rounds whose frames do not all go out (2 of them lost)
  int engage() override { return engaged.fetch_add(1) < fail_first ? 2 : 0; }
};

// The thread on the real clock, fed by the test as the loop would feed it.
class WatchdogThread : public ::testing::Test {
 protected:
  void tick_for(int periods) {
    for (int i = 0; i < periods; ++i) {
      last_end.store(clock.now_ns());
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  tandem::app::PosixClock clock;
  std::atomic<std::int64_t> last_end{0};
  CountingStop estop;
};

template <class Pred>
bool within(std::chrono::milliseconds limit, Pred done) {
  const auto give_up = std::chrono::steady_clock::now() + limit;
  while (!done()) {
    if (std::chrono::steady_clock::now() > give_up) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
}
}  // namespace

// In the loop the deadline follows the last tick's end: a healthy loop (a tick every period)
// always has one timeout ahead of it.
TEST(WatchdogLogic, LoopDeadlineFollowsTheLastTick) {
  const WatchdogLogic w(timeouts(3 * kPeriod));
  EXPECT_EQ(w.deadline_ns(WatchdogPhase::loop, 0, 0), 3 * kPeriod);
  for (std::int64_t tick = 1; tick < 100; ++tick) {
    EXPECT_EQ(w.deadline_ns(WatchdogPhase::loop, 0, tick * kPeriod), (tick + 3) * kPeriod);
  }
  // A tick stamp from before the loop began (a previous run) does not shorten the first deadline.
  EXPECT_EQ(w.deadline_ns(WatchdogPhase::loop, 100 * kPeriod, 2 * kPeriod), 103 * kPeriod);
}

// Start-up and shutdown have fixed budgets from their start; ticks do not extend them.
TEST(WatchdogLogic, BlockingPhasesHaveTheirOwnBudget) {
  const WatchdogLogic w(timeouts(3 * kPeriod, 200 * kMs, 50 * kMs));
  EXPECT_EQ(w.deadline_ns(WatchdogPhase::startup, 7, 1'000 * kMs), 7 + 200 * kMs);
  EXPECT_EQ(w.deadline_ns(WatchdogPhase::shutdown, 7, 1'000 * kMs), 7 + 50 * kMs);
  EXPECT_GT(w.deadline_ns(WatchdogPhase::idle, 0, 0), std::int64_t{1} << 62);
}

// The thread on the real clock: a loop that stops ticking is caught, and while it ticked the
// watchdog woke about once per timeout (it sleeps to the deadline), not once per period.
TEST_F(WatchdogThread, ThreadTripsWhenTheLoopStallsAndSleepsToDeadlines) {
  Watchdog dog(last_end, clock, timeouts(100 * kMs), kMs, &estop);
  dog.start(WatchdogPhase::loop);
  tick_for(100);  // 500 ms healthy
  EXPECT_FALSE(dog.tripped());
  // ~5 wake-ups in 500 ms at a 100 ms timeout; a 1 ms poll would have been ~500.
  EXPECT_LE(dog.wakeups(), 25u);
  EXPECT_TRUE(within(std::chrono::milliseconds(3000), [&] { return dog.tripped(); }));
  EXPECT_EQ(dog.trip_phase(), WatchdogPhase::loop);
  EXPECT_TRUE(within(std::chrono::milliseconds(3000),
                     [&] { return estop.engaged.load() >= Watchdog::kConfirmRounds; }));
  dog.stop();
  EXPECT_EQ(estop.engaged.load(), Watchdog::kConfirmRounds);
  EXPECT_EQ(dog.stop_failed_frames(), 0);
}

// A start-up that hangs (a bus that never answers) is the watchdog's too: no tick is expected
// then, but the phase's budget runs out and the drives get the stop.
TEST_F(WatchdogThread, HungStartupTrips) {
  Watchdog dog(last_end, clock, timeouts(10 * kMs, 150 * kMs), kMs, &estop);
  const std::int64_t t0 = clock.now_ns();
  dog.start(WatchdogPhase::startup);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_FALSE(dog.tripped());  // 100 ms of start-up: in budget (the 10 ms loop timeout is not it)
  EXPECT_TRUE(within(std::chrono::milliseconds(3000), [&] { return dog.tripped(); }));
  EXPECT_GE(clock.now_ns() - t0, 150 * kMs);
  EXPECT_EQ(dog.trip_phase(), WatchdogPhase::startup);
  EXPECT_LE(dog.wakeups(), 3u);  // asleep for the whole budget
  dog.stop();
  EXPECT_EQ(estop.engaged.load(), Watchdog::kConfirmRounds);
}

// A loop that ended cleanly and a shutdown that then hangs: tripped in the shutdown phase.
TEST_F(WatchdogThread, HungShutdownTrips) {
  Watchdog dog(last_end, clock, timeouts(20 * kMs, 30'000 * kMs, 100 * kMs), kMs, &estop);
  dog.start(WatchdogPhase::loop);
  tick_for(10);
  dog.enter(WatchdogPhase::shutdown);  // no more ticks from here: not a loop stall
  std::this_thread::sleep_for(std::chrono::milliseconds(60));
  EXPECT_FALSE(dog.tripped());
  EXPECT_TRUE(within(std::chrono::milliseconds(3000), [&] { return dog.tripped(); }));
  EXPECT_EQ(dog.trip_phase(), WatchdogPhase::shutdown);
  dog.stop();
}

// Phase changes and stop() wake the thread at once: a watchdog asleep in a 30 s start-up budget
// neither holds up the loop's tighter deadline nor the process's exit.
TEST_F(WatchdogThread, PhaseChangeAndStopWakeTheThread) {
  Watchdog dog(last_end, clock, timeouts(30 * kMs), kMs, &estop);
  dog.start(WatchdogPhase::startup);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const std::int64_t loop_start = clock.now_ns();
  dog.enter(WatchdogPhase::loop);  // and no tick ever comes
  EXPECT_TRUE(within(std::chrono::milliseconds(3000), [&] { return dog.tripped(); }));
  EXPECT_LT(clock.now_ns() - loop_start, 2'000 * kMs);
  EXPECT_EQ(dog.trip_phase(), WatchdogPhase::loop);
  dog.stop();

  Watchdog idle_dog(last_end, clock, timeouts(30 * kMs), kMs, &estop);
  idle_dog.start(WatchdogPhase::startup);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const auto t0 = std::chrono::steady_clock::now();
  idle_dog.stop();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(2));
  EXPECT_FALSE(idle_dog.tripped());
}

// A stop whose frames do not all go out is repeated until three rounds went out whole, and the
// lost frames are counted.
TEST_F(WatchdogThread, StopIsRepeatedUntilItGoesOutWhole) {
  estop.fail_first = 4;
  Watchdog dog(last_end, clock, timeouts(20 * kMs), kMs, &estop);
  dog.start(WatchdogPhase::loop);
  EXPECT_TRUE(within(std::chrono::milliseconds(5000), [&] { return dog.stop_rounds() >= 7; }));
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  dog.stop();
  EXPECT_TRUE(dog.tripped());
  EXPECT_EQ(dog.stop_rounds(), 4 + Watchdog::kConfirmRounds);
  EXPECT_EQ(dog.stop_failed_frames(), 8);
}
