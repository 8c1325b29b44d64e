// Fault injection in the closed-loop simulation. Each fault is injected at tick kInject while
// the robot is carrying the table (forward task, running state) and must end in the safety
// monitor's fault state within a stated number of ticks, with the wheels stopped.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <thread>

#include "sim_fixture.hpp"

using namespace tandem;
using namespace tandem::app;
using namespace tandem::app::testing;

namespace {

constexpr std::uint64_t kInject = 1200;  // 6 s into the forward task: mid-walk

using Action = void (*)(System&, const TickTiming&);

class AtTick final : public TickHook {
 public:
  AtTick(System& sys, std::uint64_t from, std::uint64_t count, Action a)
      : sys_(sys), from_(from), count_(count), action_(a) {}
  void before_tick(const TickTiming& t) override {
    if (t.index >= from_ && t.index < from_ + count_) action_(sys_, t);
  }

 private:
  System& sys_;
  std::uint64_t from_, count_;
  Action action_;
};

struct Outcome {
  bool reached = false;
  std::uint64_t fault_tick = 0;
  std::string faults;
  double final_base_speed_mps = 0;
  ctrl::SafetyState state = ctrl::SafetyState::init;
};

// Runs the forward task with the action at kInject (for `count` ticks) and reports when
// `expected` was latched.
Outcome run_with(Action action, const char* expected, std::uint64_t count = 1,
                 Config c = sim_config("forward", 9.0)) {
  auto sys = make_system(c);
  Outcome o;
  if (!sys) return o;
  AtTick hook(*sys, kInject, count, action);
  sys->set_hook(&hook);
  std::atomic<bool> stop{false};
  sys->run(stop);
  o.reached = has_fault(*sys, expected, &o.fault_tick);
  o.faults = fault_list(*sys);
  o.state = sys->safety().state();
  const auto& tw = robot_of(*sys).world().base_twist();
  o.final_base_speed_mps = std::hypot(tw.vx_mps, tw.vy_mps);
  sys->finish();
  return o;
}

void expect_fault_within(const Outcome& o, const char* name, std::uint64_t ticks) {
  EXPECT_TRUE(o.reached) << name << " not latched; faults: " << o.faults;
  EXPECT_EQ(o.state, ctrl::SafetyState::fault) << o.faults;
  if (o.reached) {
    EXPECT_GE(o.fault_tick, kInject) << o.faults;  // nothing before the injection
    EXPECT_LE(o.fault_tick, kInject + ticks) << name << " latched too late; " << o.faults;
  }
  EXPECT_LT(o.final_base_speed_mps, 0.01) << "base still moving at the end";
}

}  // namespace

// The whole plan (duration plan = plan + 1 s): a run cut mid-walk would safe-stop under a leader
// who keeps walking, and the gripper displacement fault that follows is the monitor doing its job.
TEST(FaultInjection, NoFaultWithoutInjection) {
  const Outcome o =
      run_with([](System&, const TickTiming&) {}, "none", 1, sim_config("forward", kDurationPlan));
  EXPECT_EQ(o.faults, "none");
  EXPECT_EQ(o.state, ctrl::SafetyState::safe_stop);
}

// Statusword goes to fault and an EMCY arrives with the next TPDO/EMCY: within 4 ticks.
TEST(FaultInjection, DriveFaultEmcy) {
  const Outcome o = run_with(
      [](System& s, const TickTiming&) { robot_of(s).drive(2).drive().inject_fault(0x2310); },
      ctrl::fault::kDriveFault);
  expect_fault_within(o, ctrl::fault::kDriveFault, 4);
  EXPECT_NE(o.faults.find(ctrl::fault::kDriveEmcy), std::string::npos) << o.faults;
}

// Heartbeat every 10 ms, master timeout 35 ms: detected within 10 ticks (50 ms).
TEST(FaultInjection, DriveHeartbeatLost) {
  const Outcome o = run_with(
      [](System& s, const TickTiming&) { robot_of(s).drive(1).drive().set_heartbeat_enabled(false); },
      ctrl::fault::kDriveHeartbeat);
  expect_fault_within(o, ctrl::fault::kDriveHeartbeat, 10);
}

// A NaN joint position is seen in the very tick it is read.
TEST(FaultInjection, NanJointReading) {
  const Outcome o = run_with([](System& s, const TickTiming&) { robot_of(s).sim_arms().set_nan_fault(0, 3); },
                             ctrl::fault::kNonFiniteInput);
  expect_fault_within(o, ctrl::fault::kNonFiniteInput, 1);
}

// Frozen joint readings with max_joint_age 20 ms: within 5 ticks.
TEST(FaultInjection, StaleJointData) {
  const Outcome o = run_with(
      [](System& s, const TickTiming&) { robot_of(s).sim_arms().set_stale_fault(1, true); },
      ctrl::fault::kJointStale);
  expect_fault_within(o, ctrl::fault::kJointStale, 5);
}

// A joint encoder that stops mid-task (the reading stays fresh and inside every limit, the
// drive alive): the grip span the two arms' FK give stops matching the rigid table once the
// team's motion has moved that joint by enough. The left shoulder (s1) frozen during the lift of
// lift_forward. (Without a fault the span changes by at most 0.4 mm over the twelve tasks; with
// s1 frozen at this tick by 1-2 mm on the level tasks, where s1 hardly moves, and 13-19 mm on
// the lifts.)
TEST(FaultInjection, FrozenJointEncoder) {
  const Outcome o = run_with(
      [](System& s, const TickTiming&) { robot_of(s).sim_arms().set_frozen_encoder(0, 1); },
      ctrl::fault::kGripSpan, 1, sim_config("lift_forward", kDurationPlan));
  std::printf("frozen encoder: latched at tick %llu (%llu after the injection); faults %s\n",
              static_cast<unsigned long long>(o.fault_tick),
              static_cast<unsigned long long>(o.fault_tick - kInject), o.faults.c_str());
  expect_fault_within(o, ctrl::fault::kGripSpan, 1000);
}

// Three consecutive ticks that take 12 ms of (simulated) time each: the third is a fault.
TEST(FaultInjection, OverrunningTicks) {
  const Outcome o = run_with(
      [](System& s, const TickTiming&) {
        auto& clock = robot_of(s).sim_clock();
        clock.sleep_until_ns(clock.now_ns() + 12'000'000);
      },
      ctrl::fault::kOverrun, 3);
  expect_fault_within(o, ctrl::fault::kOverrun, 4 * 3);  // 3 slow ticks, each skipping 2 periods
}

TEST(FaultInjection, SingleOverrunIsCountedNotAFault) {
  auto sys = make_system(sim_config("forward", 8.0));
  ASSERT_TRUE(sys);
  AtTick hook(*sys, kInject, 1, [](System& s, const TickTiming&) {
    auto& clock = robot_of(s).sim_clock();
    clock.sleep_until_ns(clock.now_ns() + 12'000'000);
  });
  sys->set_hook(&hook);
  std::atomic<bool> stop{false};
  sys->run(stop);
  EXPECT_EQ(sys->runner().stats().overruns, 1u);
  EXPECT_EQ(sys->runner().stats().skipped_periods, 2u);
  EXPECT_FALSE(has_fault(*sys, ctrl::fault::kOverrun)) << fault_list(*sys);
}

// The table is shoved sideways with 300 N: a limit (gripper displacement or arm effort) trips.
TEST(FaultInjection, LimitViolation) {
  const Outcome o = run_with(
      [](System& s, const TickTiming&) {
        auto& r = robot_of(s);
        r.world().set_external_force(Eigen::Vector3d(0.0, 300.0, 0.0), r.sim_clock().now_ns() + 2'000'000'000);
      },
      ctrl::fault::kArmEffort);
  const bool displacement = o.faults.find(ctrl::fault::kGripperDisplacement) != std::string::npos;
  const bool effort = o.faults.find(ctrl::fault::kArmEffort) != std::string::npos;
  EXPECT_TRUE(displacement || effort) << o.faults;
  EXPECT_EQ(o.state, ctrl::SafetyState::fault);
  EXPECT_LT(o.final_base_speed_mps, 0.01);
}

namespace {
// Returns NaN predictions from a chosen tick on (the estimator output going bad).
class NanAfter final : public est::Predictor {
 public:
  NanAfter(est::Predictor& inner, int after_pushes) : inner_(inner), after_(after_pushes) {}
  const char* name() const override { return "nan_after"; }
  void reset() override { inner_.reset(); }
  void push(const est::Sample& x) override {
    ++pushes_;
    inner_.push(x);
  }
  bool ready() const override { return inner_.ready(); }
  void predict(int horizon, est::Prediction& out) override {
    inner_.predict(horizon, out);
    if (pushes_ > after_) out[3][0] = std::numeric_limits<float>::quiet_NaN();
  }

 private:
  est::Predictor& inner_;
  int after_;
  int pushes_ = 0;
};
}  // namespace

// Intent mode: the controller falls back to follow at once; a sustained bad output becomes a
// fault after safety.max_prediction_invalid_ticks (20 in config/sim.yaml).
TEST(FaultInjection, EstimatorOutputNan) {
  Config c = sim_config("forward", 9.0, ctrl::ControlMode::intent);
  auto sys = make_system(c);
  ASSERT_TRUE(sys);
  NanAfter bad(*sys->predictor(), 1000);
  sys->replace_predictor_for_test(&bad);
  std::atomic<bool> stop{false};
  sys->run(stop);
  std::uint64_t tick = 0;
  ASSERT_TRUE(has_fault(*sys, ctrl::fault::kPrediction, &tick)) << fault_list(*sys);
  // Pushes start once the estimate is valid, a few ticks after start: the fault comes within
  // 20 invalid ticks of the first bad prediction, wherever that fell.
  const std::uint64_t bad_from = tick - static_cast<std::uint64_t>(c.safety.max_prediction_invalid_ticks);
  EXPECT_GE(bad_from, 1000u);
  EXPECT_LE(bad_from, 1100u);
  EXPECT_EQ(sys->safety().state(), ctrl::SafetyState::fault);
  EXPECT_GT(sys->controller().output().fallback_events, 0u);
}

namespace {
// What the stalled tick saw from inside the stall, before it returned to the loop.
struct DuringStall {
  bool tripped = false;
  std::uint64_t posted = 0;            // frames in the sim bus's injection port
  std::uint64_t controller_tx = 0;     // frames the controller endpoint had sent by then
  std::uint64_t controller_tx_before = 0;
  int drives_enabled = 0;              // still operation_enabled (simulated time is frozen)
  std::int64_t sim_time_before_ns = 0;
  std::int64_t sim_time_after_ns = 0;
  int drives_enabled_two_ticks_later = -1;  // the loop's own safe stop would still be ramping
};
DuringStall g_stall;

int drives_enabled(sim::SimRobot& r) {
  int n = 0;
  for (int w = 0; w < 4; ++w) n += r.drive(w).drive().state() == hal::DriveState::operation_enabled ? 1 : 0;
  return n;
}
}  // namespace

// The loop stalls (a tick blocks in wall time): the watchdog thread trips after its lockstep
// timeout (150 ms here) and posts the quick-stop/NMT stop frames into the sim bus's injection
// port itself. Checked from inside the stall, before the loop runs another line of its own:
// the stop's three rounds of six frames (4 quick-stop RPDOs, SYNC, NMT stop) are already on
// the bus, the controller
// endpoint sent nothing meanwhile, and the drives are still enabled because simulated time is
// frozen. When time moves again the drives stop, and the stalled tick latches the fault.
TEST(FaultInjection, StalledLoopTripsWatchdog) {
  Config c = sim_config("forward", 9.0);
  c.watchdog.lockstep_timeout_ns = 150'000'000;
  auto sys = make_system(c);
  ASSERT_TRUE(sys);
  g_stall = DuringStall{};
  AtTick hook(*sys, kInject, 3, [](System& s, const TickTiming& t) {
    sim::SimRobot& r = robot_of(s);
    if (t.index == kInject + 2) {
      g_stall.drives_enabled_two_ticks_later = drives_enabled(r);
      return;
    }
    if (t.index != kInject) return;
    g_stall.sim_time_before_ns = r.sim_clock().now_ns();
    g_stall.controller_tx_before = r.controller_bus().counters().tx_frames;
    // Stall until the watchdog has tripped and had time to post (bounded: 3 s of wall time).
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(3);
    while (std::chrono::steady_clock::now() < give_up &&
           !(s.watchdog()->tripped() && r.can_network().posted() >= 18)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));  // nothing more should come
    g_stall.tripped = s.watchdog()->tripped();
    g_stall.posted = r.can_network().posted();
    g_stall.controller_tx = r.controller_bus().counters().tx_frames;
    g_stall.drives_enabled = drives_enabled(r);
    g_stall.sim_time_after_ns = r.sim_clock().now_ns();
  });
  sys->set_hook(&hook);
  std::atomic<bool> stop{false};
  sys->run(stop);
  ASSERT_NE(sys->watchdog(), nullptr);
  EXPECT_TRUE(sys->watchdog()->tripped());
  // Inside the stall: the stop is on the bus, and it came from the watchdog's port.
  EXPECT_TRUE(g_stall.tripped);
  EXPECT_EQ(g_stall.posted, 18u);  // Watchdog::kConfirmRounds rounds, each sent whole
  EXPECT_EQ(sys->watchdog()->stop_rounds(), Watchdog::kConfirmRounds);
  EXPECT_EQ(sys->watchdog()->stop_failed_frames(), 0);
  EXPECT_EQ(g_stall.controller_tx, g_stall.controller_tx_before);
  EXPECT_EQ(g_stall.sim_time_after_ns, g_stall.sim_time_before_ns);
  EXPECT_EQ(g_stall.drives_enabled, 4);
  EXPECT_EQ(g_stall.drives_enabled_two_ticks_later, 0);
  // After: the bus took all of them onto the wire (as the controller's frames), drives obeyed.
  EXPECT_EQ(robot_of(*sys).can_network().stats().injected, 18u);
  EXPECT_EQ(robot_of(*sys).can_network().post_rejected(), 0u);
  std::uint64_t tick = 0;
  ASSERT_TRUE(has_fault(*sys, kWatchdogFault, &tick)) << fault_list(*sys);
  EXPECT_EQ(tick, kInject);  // the stalled tick itself sees the flag once it resumes
  EXPECT_EQ(sys->safety().state(), ctrl::SafetyState::fault);
  const auto& tw = robot_of(*sys).world().base_twist();
  EXPECT_LT(std::hypot(tw.vx_mps, tw.vy_mps), 0.01);
  EXPECT_EQ(drives_enabled(robot_of(*sys)), 0);
}

// The watchdog covers the blocking phases around the loop, not only the loop: it is already
// watching once start-up has run, watches the loop while it ticks, the shutdown after it, and
// is gone only when shutdown is over. A clean run never trips it.
TEST(FaultInjection, WatchdogWatchesStartupLoopAndShutdown) {
  Config c = sim_config("forward", 0.5);
  auto sys = make_system(c);
  ASSERT_TRUE(sys);
  ASSERT_NE(sys->watchdog(), nullptr);
  EXPECT_EQ(sys->watchdog()->phase(), WatchdogPhase::startup);
  static WatchdogPhase during;
  during = WatchdogPhase::idle;
  AtTick hook(*sys, 10, 1, [](System& s, const TickTiming&) { during = s.watchdog()->phase(); });
  sys->set_hook(&hook);
  std::atomic<bool> stop{false};
  sys->run(stop);
  EXPECT_EQ(during, WatchdogPhase::loop);
  EXPECT_EQ(sys->watchdog()->phase(), WatchdogPhase::shutdown);
  sys->finish();
  EXPECT_EQ(sys->watchdog()->phase(), WatchdogPhase::idle);
  EXPECT_FALSE(sys->watchdog()->tripped());
  EXPECT_EQ(sys->summary().watchdog_trip_phase, "");
}
