#include <gtest/gtest.h>

#include <atomic>
#include <memory>
#include <vector>

#include "app/runner.hpp"
#include "hal/sim/sim_clock.hpp"

using tandem::app::Periodic;
using tandem::app::Runner;
using tandem::app::TickTiming;

namespace {
constexpr std::int64_t kPeriod = 5'000'000;

// A tick that records what it was told and, on chosen ticks, takes `work_ns` of simulated
// time (the world moves on while it computes: exactly what an overrun is).
class Recorder final : public Periodic {
 public:
  explicit Recorder(tandem::sim::SimClock& c) : clock_(c) {}
  void step(const TickTiming& t) override {
    starts.push_back(clock_.now_ns());
    skipped.push_back(t.skipped_periods);
    if (t.index == slow_tick) clock_.sleep_until_ns(clock_.now_ns() + work_ns);
  }
  bool finished() const override { return false; }
  void prepare() override { prepared.push_back(clock_.now_ns()); }
  std::vector<std::int64_t> prepared;
  std::vector<std::int64_t> starts;
  std::vector<std::int64_t> skipped;
  std::uint64_t slow_tick = ~0ULL;
  std::int64_t work_ns = 0;

 private:
  tandem::sim::SimClock& clock_;
};
}  // namespace

TEST(Runner, AbsoluteDeadlinesInLockstep) {
  tandem::sim::SimClock clock;
  auto runner = std::make_unique<Runner>(clock, clock, kPeriod);
  Recorder rec(clock);
  rec.starts.reserve(100);
  std::atomic<bool> stop{false};
  runner->run(rec, stop, 100);
  ASSERT_EQ(rec.starts.size(), 100u);
  for (std::size_t i = 0; i < rec.starts.size(); ++i) {
    EXPECT_EQ(rec.starts[i], static_cast<std::int64_t>(i + 1) * kPeriod);
  }
  EXPECT_EQ(runner->stats().overruns, 0u);
  EXPECT_EQ(runner->tick_counter().load(), 100u);
  EXPECT_EQ(runner->stats().wakeup_latency.max_ns(), 0);
}

TEST(Runner, OverrunSkipsWholePeriodsWithoutCatchUpBurst) {
  tandem::sim::SimClock clock;
  auto runner = std::make_unique<Runner>(clock, clock, kPeriod);
  Recorder rec(clock);
  rec.slow_tick = 10;
  rec.work_ns = 12'000'000;  // 2.4 periods
  std::atomic<bool> stop{false};
  runner->run(rec, stop, 20);
  // Tick 10 starts at 55 ms and ends at 67 ms; deadlines 60 and 65 are gone, 70 is next.
  EXPECT_EQ(rec.starts[10], 55'000'000);
  EXPECT_EQ(rec.starts[11], 70'000'000);
  EXPECT_EQ(rec.starts[12], 75'000'000);  // back to one per period: no burst
  EXPECT_EQ(rec.skipped[11], 2);
  EXPECT_EQ(rec.skipped[12], 0);
  EXPECT_EQ(runner->stats().overruns, 1u);
  EXPECT_EQ(runner->stats().skipped_periods, 2u);
  EXPECT_EQ(runner->stats().max_skipped_periods, 2);
}

TEST(Runner, StopFlagEndsTheRun) {
  tandem::sim::SimClock clock;
  auto runner = std::make_unique<Runner>(clock, clock, kPeriod);
  Recorder rec(clock);
  std::atomic<bool> stop{true};
  runner->run(rec, stop, 0);
  EXPECT_EQ(rec.starts.size(), 0u);
}

// With a warm-up the runner wakes that long before every deadline for prepare(), and the ticks
// still start on their deadlines; a tick that overran past a warm-up point skips it instead of
// delaying the next deadline.
TEST(Runner, WarmUpPreparesBeforeEveryDeadline) {
  tandem::sim::SimClock clock;
  auto runner = std::make_unique<Runner>(clock, clock, kPeriod, 300'000);
  Recorder rec(clock);
  rec.slow_tick = 5;
  rec.work_ns = kPeriod - 100'000;  // ends 100 us before the next deadline: past its warm-up
  std::atomic<bool> stop{false};
  runner->run(rec, stop, 10);
  ASSERT_EQ(rec.starts.size(), 10u);
  for (std::size_t i = 0; i < rec.starts.size(); ++i) {
    EXPECT_EQ(rec.starts[i], static_cast<std::int64_t>(i + 1) * kPeriod);
  }
  ASSERT_EQ(rec.prepared.size(), 9u);  // no warm-up for tick 6: its warm-up point had passed
  for (std::size_t i = 0; i < rec.prepared.size(); ++i) {
    const std::int64_t deadline = static_cast<std::int64_t>(i < 6 ? i + 1 : i + 2) * kPeriod;
    EXPECT_EQ(rec.prepared[i], deadline - 300'000) << i;
  }
  EXPECT_EQ(runner->stats().overruns, 0u);
}
