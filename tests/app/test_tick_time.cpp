// The tick's own wiring against fake HALs: the frame time against the times the backends read
// their data at, and the writes' results reaching the monitor.
// The frame time of a tick against the times the backends read their data at. A read that takes
// time (a CAN drain, a TCG stall, a physics catch-up) must not make the monitor judge ages at an
// earlier instant than the backend judged its own freshness: found on CI's HIL, where the
// CANopen master called the base stale one tick before the monitor named the silent drive.
#include <gtest/gtest.h>

#include "app/config.hpp"
#include "app/tick.hpp"

using namespace tandem;

namespace {

// Every now_ns() is 1 ms later than the one before: each HAL read takes time.
class SteppingClock final : public hal::Clock {
 public:
  std::int64_t now_ns() const override { return t_ns_ += 1'000'000; }
  void sleep_until_ns(std::int64_t deadline_ns) override {
    if (deadline_ns > t_ns_) t_ns_ = deadline_ns;
  }

 private:
  mutable std::int64_t t_ns_ = 1'000'000'000;
};

class Arms final : public hal::ArmJoints {
 public:
  explicit Arms(hal::Clock& c) : clock_(c) {}
  hal::Status read(int, hal::JointState& out) override {
    out = {};
    out.stamp_ns = clock_.now_ns();
    return hal::Status::ok;
  }
  hal::Status write(int, const hal::JointCommand&) override { return hal::Status::ok; }

 private:
  hal::Clock& clock_;
};

// Judges its own freshness as the CANopen master does: stale once the newest TPDO is older than
// the limit at the moment of the read. Drive 2 went silent at `silent_since_ns`.
class Base final : public hal::WheelBase {
 public:
  Base(hal::Clock& c, std::int64_t limit_ns, std::int64_t silent_since_ns)
      : clock_(c), limit_ns_(limit_ns), silent_ns_(silent_since_ns) {}
  hal::Status read(hal::WheelBaseState& out) override {
    const std::int64_t now = clock_.now_ns();
    out = {};
    out.stamp_ns = now;
    hal::Status st = hal::Status::ok;
    for (int w = 0; w < hal::kWheels; ++w) {
      hal::DriveStatus& d = out.drive[static_cast<std::size_t>(w)];
      d.heartbeat_ok = true;
      d.state = hal::DriveState::operation_enabled;
      d.last_tpdo_ns = w == 1 ? silent_ns_ : now;
      if (now - d.last_tpdo_ns > limit_ns_) st = hal::Status::stale;
    }
    return st;
  }
  hal::Status write(const hal::WheelCommand&) override { return hal::Status::ok; }

 private:
  hal::Clock& clock_;
  std::int64_t limit_ns_, silent_ns_;
};

}  // namespace

TEST(TickTime, FrameTimeIsNotEarlierThanAnyRead) {
  app::ConfigResult r = app::load_config_file("config/sim.yaml");
  ASSERT_TRUE(r.ok());
  const app::Config& c = r.config;
  SteppingClock clock;
  Arms arms(clock);
  // The silent drive crosses the TPDO age limit between the tick's first read and its last.
  const std::int64_t limit_ns = c.safety.max_tpdo_age_ns;
  // (Clock reads from here: the tick's arms at +1, +2 ms, the base at +3 ms, each 1 ms apart.)
  Base base(clock, limit_ns, clock.now_ns() + 1'500'000 - limit_ns);
  ctrl::StateEstimator estimator(c.estimator);
  ctrl::Controller controller(c.control);
  ctrl::SafetyMonitor safety(c.safety);
  app::ControlTick tick(clock, arms, base, estimator, nullptr, controller, safety,
                        app::TickSettings{});
  tick.step(app::TickTiming{});
  const ctrl::SensorFrame& f = tick.last_frame();
  ASSERT_EQ(f.base_status, hal::Status::stale);
  EXPECT_GE(f.now_ns, f.base.stamp_ns);
  for (const hal::JointState& a : f.arm) EXPECT_GE(f.now_ns, a.stamp_ns);
  // What the monitor computes for the drive from this frame agrees with the backend's verdict.
  EXPECT_GT(f.now_ns - f.base.drive[1].last_tpdo_ns, limit_ns);
}

namespace {

// A base whose drives are healthy but whose write fails from `fail_from` writes on.
class FailingBase final : public hal::WheelBase {
 public:
  explicit FailingBase(hal::Clock& c, int fail_from) : clock_(c), fail_from_(fail_from) {}
  hal::Status read(hal::WheelBaseState& out) override {
    const std::int64_t now = clock_.now_ns();
    out = {};
    out.stamp_ns = now;
    for (hal::DriveStatus& d : out.drive) {
      d.heartbeat_ok = true;
      d.state = enabled_ ? hal::DriveState::operation_enabled : hal::DriveState::switch_on_disabled;
      d.last_tpdo_ns = now;
    }
    return hal::Status::ok;
  }
  hal::Status write(const hal::WheelCommand& cmd) override {
    enabled_ = cmd.request == hal::DriveRequest::enable;
    return ++writes_ >= fail_from_ ? hal::Status::failed : hal::Status::ok;
  }
  int writes() const { return writes_; }

 private:
  hal::Clock& clock_;
  int fail_from_;
  int writes_ = 0;
  bool enabled_ = false;
};

class ArmPresser final : public hal::OperatorInput {
 public:
  hal::Status read(hal::OperatorInputs& out) override {
    out = {};
    out.command = hal::OperatorCommand::arm;  // an operator who keeps pressing arm
    return hal::Status::ok;
  }
  void publish(const hal::OperatorStatus&) override {}
};

class FixedClock final : public hal::Clock {
 public:
  std::int64_t now_ns() const override { return t_ns; }
  void sleep_until_ns(std::int64_t d) override { t_ns = d; }
  std::int64_t t_ns = 1'000'000'000;
};

}  // namespace

TEST(TickWrites, FailedWritesReachTheMonitorAsAFault) {
  app::ConfigResult r = app::load_config_file("config/sim.yaml");
  ASSERT_TRUE(r.ok());
  const app::Config& c = r.config;
  FixedClock clock;
  Arms arms(clock);
  FailingBase base(clock, 20);
  ArmPresser op;
  ctrl::StateEstimator estimator(c.estimator);
  ctrl::Controller controller(c.control);
  ctrl::SafetyMonitor safety(c.safety);
  app::ControlTick tick(clock, arms, base, estimator, nullptr, controller, safety,
                        app::TickSettings{});
  tick.set_operator(&op);
  bool ran = false;
  for (std::uint64_t i = 0; i < 40 && !safety.has_fault(ctrl::fault::kWriteFailed); ++i) {
    clock.t_ns += 5'000'000;
    app::TickTiming t;
    t.index = i;
    tick.step(t);
    ran = ran || safety.state() == ctrl::SafetyState::running;
  }
  EXPECT_TRUE(ran) << "never armed: " << tick.operator_status().last_reason;
  ASSERT_TRUE(safety.has_fault(ctrl::fault::kWriteFailed));
  // Latched in the tick after the second failed write in a row (writes 20 and 21): that tick's
  // own write (22, the stop) is the last.
  EXPECT_EQ(base.writes(), 22);
}
