// Late ticks on the simulated robot (issue 13): a stall the estimator bridges leaves the
// measured velocity smooth, and a longer one restarts the predictor's window, which refills
// before feed-forward resumes. Staleness limits are widened here (as the HIL does for TCG) so
// that the stall itself is not the fault it would be on the robot's 20 ms limits.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <vector>

#include "sim_fixture.hpp"

using namespace tandem;
using namespace tandem::app;
using namespace tandem::app::testing;

namespace {

constexpr std::uint64_t kStallTick = 1200;  // 6 s into the forward task: mid-walk

struct Trace final : TickHook {
  Trace(System& s, std::int64_t stall) : sys(s), stall_ns(stall) {}
  void before_tick(const TickTiming& t) override {
    if (t.index > 0) {
      const TelemetryRow& r = sys.tick().last_row();
      speed.push_back(std::hypot(r.table_velocity_mps[0], r.table_velocity_mps[1]));
      ref_speed.push_back(std::hypot(r.reference_velocity_mps[0], r.reference_velocity_mps[1]));
      intent.push_back(r.intent_used != 0);
    }
    if (t.index == kStallTick) {
      auto& clock = robot_of(sys).sim_clock();
      clock.sleep_until_ns(clock.now_ns() + stall_ns);
    }
  }
  System& sys;
  std::int64_t stall_ns;
  std::vector<double> speed, ref_speed;  // per tick: measured and true table speed
  std::vector<bool> intent;              // per tick: feed-forward used
};

struct Result {
  double max_speed = 0;      // measured table speed, 40 ticks after the stall
  double max_ref_speed = 0;  // the leader's, over the whole run
  int intent_off_ticks = 0;  // after the stall until feed-forward is back
  bool resumed = false;
  std::string faults;
};

Result run_stall(std::int64_t stall_ns) {
  // The whole plan (duration plan): a run cut mid-walk ends in a displacement fault of its own
  // (the leader walks on while the base stops), which is not what this test is about.
  Config c = sim_config("forward", kDurationPlan, ctrl::ControlMode::intent);
  c.safety.max_tpdo_age_ns = c.safety.max_base_age_ns = c.safety.max_joint_age_ns = 1'000'000'000;
  c.can.heartbeat_consumer_ms = 1000;  // the drives' own watch of the master's heartbeat
  auto sys = make_system(c);
  Result res;
  if (!sys) return res;
  Trace trace(*sys, stall_ns);
  sys->set_hook(&trace);
  std::atomic<bool> stop{false};
  sys->run(stop);
  res.faults = fault_list(*sys);
  sys->finish();
  for (std::size_t i = kStallTick; i < kStallTick + 40; ++i) {
    res.max_speed = std::max(res.max_speed, trace.speed[i]);
  }
  for (double v : trace.ref_speed) res.max_ref_speed = std::max(res.max_ref_speed, v);
  EXPECT_TRUE(trace.intent[kStallTick - 1]);  // feed-forward was on before the stall
  for (std::size_t i = kStallTick; i < trace.intent.size(); ++i) {
    if (trace.intent[i]) {
      res.resumed = true;
      break;
    }
    ++res.intent_off_ticks;
  }
  return res;
}

}  // namespace

// 20 ms late (3 periods, bridged): the measured velocity does not jump, feed-forward goes on.
TEST(LateTicks, ABridgedStallLeavesTheVelocitySmooth) {
  const Result r = run_stall(15'000'000);
  EXPECT_EQ(r.faults, "none");
  // The exact no-spike property is the estimator's test (LateTicksAreBridgedWithoutAVelocitySpike);
  // in the closed loop: no fault, feed-forward uninterrupted, the speed within the leader's.
  EXPECT_LE(r.max_speed, 1.2 * r.max_ref_speed) << r.max_speed << " vs " << r.max_ref_speed;
  EXPECT_TRUE(r.resumed);
  EXPECT_LE(r.intent_off_ticks, 1);
}

// 100 ms late (beyond the 50 ms bridge): the window restarts and feed-forward waits until the
// filter has warmed up and the window holds 150 new samples again.
TEST(LateTicks, ALongStallRestartsThePredictorWhichRefills) {
  const Result r = run_stall(100'000'000);
  EXPECT_EQ(r.faults, "none");
  EXPECT_TRUE(r.resumed);
  EXPECT_GE(r.intent_off_ticks, 150);
  EXPECT_LT(r.intent_off_ticks, 400);
  // The restarted filter knows no velocity at first (it starts at rest), so the error is up to
  // the walking speed while it warms up; what must not happen is a spike: before, the 100 ms of
  // motion went in as one 5 ms sample, ~20 times the walking speed.
  EXPECT_LE(r.max_speed, 1.2 * r.max_ref_speed) << r.max_speed << " vs " << r.max_ref_speed;
}
