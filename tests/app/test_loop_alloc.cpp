// Real-time proof for the whole loop: over 10,000 closed-loop ticks after start-up (HAL read
// over the CANopen master and the simulated bus, state estimation, 50-step MLP rollout,
// control, safety, HAL write, telemetry push, the run's metrics with the simulator's ground
// truth) the loop thread makes no heap allocation.
// The counting allocator (tests/support/alloc_counter.hpp) sees operator new and, on glibc
// without ASan, malloc; it counts only the loop thread, so the logger and watchdog threads
// (which may allocate in stdio) do not blur the result. Under qemu-user (the aarch64 run) the
// window is 1,000 ticks; natively and under ASan it is the full 10,000.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>
#include <unistd.h>

#include "sim_fixture.hpp"
#include "support/alloc_counter.hpp"
#include "support/emulation.hpp"

using namespace tandem;
using namespace tandem::app;
using namespace tandem::app::testing;

namespace {

constexpr std::uint64_t kFrom = 1000;  // start-up done, window full, running

// Counts on the loop thread from kFrom to kFrom + ticks; `leak_at` allocates once on purpose
// (the self-test that proves the counter sees the loop thread).
class Window final : public TickHook {
 public:
  Window(System& sys, std::uint64_t leak_at, std::uint64_t ticks)
      : sys_(sys), leak_at_(leak_at), ticks_(ticks) {}
  void before_tick(const TickTiming& t) override {
    if (t.index == kFrom) {
      tandem::testing::count_allocations_on_this_thread(true);
      truth_at_start_ = sys_.tick().metrics().interaction.truth_samples();
    }
    if (t.index == leak_at_) sink_ = new int(static_cast<int>(t.index));
    if (t.index == kFrom + ticks_) {
      tandem::testing::count_allocations_on_this_thread(false);
      done_ = true;
      running_at_end_ = sys_.safety().state() == ctrl::SafetyState::running;
      truth_counted_ = sys_.tick().metrics().interaction.truth_samples() - truth_at_start_;
    }
  }
  bool done() const { return done_; }
  // The counted ticks were the controller's full path, not a safe stop's.
  bool running_at_end() const { return running_at_end_; }
  // Ticks in the window whose interaction metrics took a ground-truth sample.
  std::uint64_t truth_counted() const { return truth_counted_; }
  ~Window() override { delete sink_; }

 private:
  System& sys_;
  std::uint64_t leak_at_;
  std::uint64_t ticks_;
  int* volatile sink_ = nullptr;
  bool done_ = false;
  bool running_at_end_ = false;
  std::uint64_t truth_at_start_ = 0;
  std::uint64_t truth_counted_ = 0;
};

long count_loop_allocations(std::uint64_t leak_at, ctrl::ControlMode mode, std::uint64_t ticks,
                            PredictorKind predictor = PredictorKind::float_mlp) {
  // Two seconds past the window so the run is still going when counting stops.
  const double duration_s = static_cast<double>(kFrom + ticks) * 0.005 + 2.0;
  Config c = sim_config("open_long", duration_s, mode);
  c.model.predictor = predictor;
  c.telemetry.log_path = "/tmp/tandem_app_alloc_" + std::to_string(getpid()) + ".csv";
  auto sys = make_system(c);
  if (!sys) return -1;
  // config/sim.yaml ships with the run-time guard on, so the counted ticks include it.
  EXPECT_STREQ(sys->predictor()->name(), predictor == PredictorKind::oracle ? "oracle" : "guarded");
  Window w(*sys, leak_at, ticks);
  sys->set_hook(&w);
  tandem::testing::reset_allocations();
  std::atomic<bool> stop{false};
  sys->run(stop);
  tandem::testing::count_allocations_on_this_thread(false);
  EXPECT_TRUE(w.done()) << "run ended after " << sys->runner().stats().ticks << " ticks";
  EXPECT_TRUE(w.running_at_end()) << fault_list(*sys);
  EXPECT_EQ(w.truth_counted(), ticks);
  EXPECT_GT(sys->tick().last_prediction_steps(), 0);
  sys->finish();
  std::remove(c.telemetry.log_path.c_str());
  return tandem::testing::allocations();
}

std::uint64_t window_ticks() {
  return static_cast<std::uint64_t>(tandem::testing::scaled(10'000, 1'000, "counted ticks"));
}

}  // namespace

TEST(LoopAllocations, CounterSeesAnAllocationOnTheLoopThread) {
  // operator new and, where replaced, the malloc under it: one or two counts.
  EXPECT_GE(count_loop_allocations(kFrom + 10, ctrl::ControlMode::follow, 100), 1);
}

TEST(LoopAllocations, NoneOverTenThousandTicksFollow) {
  EXPECT_EQ(count_loop_allocations(~0ULL, ctrl::ControlMode::follow, window_ticks()), 0);
}

TEST(LoopAllocations, NoneOverTenThousandTicksIntent) {
  EXPECT_EQ(count_loop_allocations(~0ULL, ctrl::ControlMode::intent, window_ticks()), 0);
}

TEST(LoopAllocations, NoneOverTenThousandTicksPreview) {
  EXPECT_EQ(count_loop_allocations(~0ULL, ctrl::ControlMode::preview, window_ticks()), 0);
}

// The oracle reads the simulated leader 50 times a tick: still nothing allocated.
TEST(LoopAllocations, NoneOverTenThousandTicksPreviewWithTheOracle) {
  EXPECT_EQ(count_loop_allocations(~0ULL, ctrl::ControlMode::preview, window_ticks(),
                                   PredictorKind::oracle),
            0);
}
