#pragma once
#include <atomic>
#include <memory>

#include "app/backend.hpp"
#include "app/posix_clock.hpp"
#include "hal/canopen/master.hpp"
#include "hal/sim/sim_robot.hpp"

namespace tandem::app {

// A simulated clock paced by the wall clock (`tandem run --realtime` on the sim backend): the
// simulation advances to each deadline, then the thread sleeps until that deadline in real
// time. now_ns() is real time (mapped onto simulated time at start-up), so wake-up latency and
// overruns are real.
class PacedClock final : public hal::Clock {
 public:
  explicit PacedClock(sim::SimClock& sim);
  std::int64_t now_ns() const override;
  void sleep_until_ns(std::int64_t deadline_ns) override;

 private:
  sim::SimClock& sim_;
  PosixClock wall_;
  std::int64_t offset_ns_;  // wall - sim at start-up
};

// The sim's CAN bus is single-threaded, so the watchdog cannot send on it from its thread.
// In lockstep that costs nothing: while the loop is stalled, simulated time (and every drive)
// is frozen too. The trip is therefore recorded from the watchdog thread and the quick-stop /
// NMT stop frames go out on the loop thread before the next tick, ahead of anything else.
class DeferredCanStop final : public EmergencyStop {
 public:
  DeferredCanStop(hal::CanBus& bus, const canopen::MasterConfig& config)
      : bus_(bus), config_(config) {}
  void engage() override { pending_.store(true, std::memory_order_release); }
  // Loop thread.
  void service();
  std::uint64_t sent() const { return sent_; }

 private:
  hal::CanBus& bus_;
  canopen::MasterConfig config_;
  std::atomic<bool> pending_{false};
  std::uint64_t sent_ = 0;
};

class SimBackend final : public RobotBackend, private ReferenceVelocity {
 public:
  SimBackend(const Config& c, sim::Task task, bool realtime);
  const char* name() const override { return "sim"; }
  hal::Clock& loop_clock() override;
  hal::ArmJoints& arms() override { return robot_->arms(); }
  hal::WheelBase& base() override { return *master_; }
  bool lockstep() const override { return !paced_; }
  bool start(std::string& error) override { return master_->start(error); }
  EmergencyStop& emergency_stop() override { return *estop_; }
  void before_tick() override { estop_->service(); }
  const ReferenceVelocity* reference() const override { return this; }
  void shutdown() override;
  double plan_duration_s() const override { return robot_->world().plan().duration_s; }
  bool goal_error_m(double& out) const override;

  sim::SimRobot& robot() { return *robot_; }
  canopen::CanopenWheelBase& master() { return *master_; }

 private:
  ctrl::Vec3 velocity_mps() const override;

  std::unique_ptr<sim::SimRobot> robot_;
  std::unique_ptr<PacedClock> paced_;
  std::unique_ptr<canopen::CanopenWheelBase> master_;
  std::unique_ptr<DeferredCanStop> estop_;
};

canopen::MasterConfig master_config(const Config& c);
sim::SimRobotConfig sim_robot_config(const Config& c);

}  // namespace tandem::app
