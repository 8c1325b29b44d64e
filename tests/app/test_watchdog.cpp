#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "app/posix_clock.hpp"
#include "app/watchdog.hpp"

using tandem::app::WatchdogLogic;

namespace {
constexpr std::int64_t kPeriod = 5'000'000;
}

TEST(WatchdogLogic, HealthyLoopNeverTrips) {
  WatchdogLogic w(3 * kPeriod);
  for (std::uint64_t tick = 0; tick < 1000; ++tick) {
    // Watchdog polls 5 times per period; the counter moves once per period.
    for (int k = 0; k < 5; ++k) {
      EXPECT_FALSE(w.observe(tick, static_cast<std::int64_t>(tick) * kPeriod + k * 1'000'000));
    }
  }
  EXPECT_FALSE(w.tripped());
}

TEST(WatchdogLogic, TripsOnceAfterThreeMissedPeriods) {
  WatchdogLogic w(3 * kPeriod);
  EXPECT_FALSE(w.observe(10, 0));
  EXPECT_FALSE(w.observe(10, 3 * kPeriod));  // exactly 3 periods: not yet "more than"
  EXPECT_TRUE(w.observe(10, 3 * kPeriod + 1));
  EXPECT_TRUE(w.tripped());
  EXPECT_FALSE(w.observe(10, 10 * kPeriod));  // reported once
  EXPECT_FALSE(w.observe(11, 11 * kPeriod));  // a late tick does not un-latch it
  EXPECT_TRUE(w.tripped());
}

TEST(WatchdogLogic, ProgressResetsTheTimer) {
  WatchdogLogic w(3 * kPeriod);
  w.observe(1, 0);
  w.observe(2, 2 * kPeriod);
  EXPECT_FALSE(w.observe(2, 5 * kPeriod));  // 3 periods after the last progress
  EXPECT_TRUE(w.observe(2, 5 * kPeriod + 1));
}

namespace {
struct CountingStop final : tandem::app::EmergencyStop {
  std::atomic<int> engaged{0};
  int fail_first = 0;  // rounds whose frames do not all go out (2 of them lost)
  int engage() override { return engaged.fetch_add(1) < fail_first ? 2 : 0; }
};
}  // namespace

// The thread around the logic, on the real clock: a loop that stops ticking is caught.
TEST(Watchdog, ThreadTripsWhenCounterStalls) {
  tandem::app::PosixClock clock;
  std::atomic<std::uint64_t> ticks{0};
  CountingStop estop;
  tandem::app::Watchdog dog(ticks, clock, 300'000'000, 1'000'000, &estop);
  dog.start();
  for (int i = 0; i < 20; ++i) {  // 100 ms healthy
    ticks.fetch_add(1);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_FALSE(dog.tripped());
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));  // stall
  EXPECT_TRUE(dog.tripped());
  dog.stop();
  EXPECT_EQ(estop.engaged.load(), tandem::app::Watchdog::kConfirmRounds);
  EXPECT_EQ(dog.stop_failed_frames(), 0);
}

// A stop whose frames do not all go out is repeated until three rounds went out whole, and the
// lost frames are counted.
TEST(Watchdog, StopIsRepeatedUntilItGoesOutWhole) {
  tandem::app::PosixClock clock;
  std::atomic<std::uint64_t> ticks{0};
  CountingStop estop;
  estop.fail_first = 4;
  tandem::app::Watchdog dog(ticks, clock, 20'000'000, 1'000'000, &estop);
  dog.start();
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (dog.stop_rounds() < 7 && std::chrono::steady_clock::now() < give_up) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  dog.stop();
  EXPECT_TRUE(dog.tripped());
  EXPECT_EQ(dog.stop_rounds(), 4 + tandem::app::Watchdog::kConfirmRounds);
  EXPECT_EQ(dog.stop_failed_frames(), 8);
}
