#pragma once
#include <memory>
#include <optional>
#include <string>

#include "app/backend.hpp"
#include "app/posix_clock.hpp"
#include "hal/canopen/master.hpp"
#include "hal/sim/recorded_leader.hpp"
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

// The watchdog's stop: engage() runs on the watchdog thread and sends quick-stop and NMT stop on
// a bus that thread may use while the loop is stuck. On SocketCAN that is the bus itself (send()
// is thread-safe). In simulation it is the sim bus's injection port (hal/sim/sim_can_bus.hpp),
// posting as the controller's endpoint; the bus takes the frames onto the wire on its own
// delivery path, so the loop's tick code never forwards them. In lockstep, simulated time is
// frozen while the loop stalls: the frames are on the bus at once and act as soon as simulated
// time moves again.
class CanEmergencyStop final : public EmergencyStop {
 public:
  CanEmergencyStop(hal::CanBus& bus, const canopen::MasterConfig& config)
      : bus_(bus), config_(config) {}
  int engage() override;

 private:
  hal::CanBus& bus_;  // used by the watchdog thread only (an injection port's only producer)
  canopen::MasterConfig config_;
};

class SimBackend final : public RobotBackend, private ReferenceVelocity {
 public:
  // `leader`: a recorded path the simulated human follows instead of `task`'s plan.
  SimBackend(const Config& c, sim::Task task, bool realtime,
             const sim::RecordedLeader* leader = nullptr);
  const char* name() const override { return "sim"; }
  hal::Clock& loop_clock() override;
  hal::ArmJoints& arms() override { return robot_->arms(); }
  hal::WheelBase& base() override { return *master_; }
  bool lockstep() const override { return !paced_; }
  bool start(std::string& error) override { return master_->start(error); }
  EmergencyStop& emergency_stop() override { return *estop_; }
  const ReferenceVelocity* reference() const override { return this; }
  void shutdown() override;
  std::unique_ptr<hal::OperatorInput> scripted_operator(const OperatorConfig& config) override;
  double plan_duration_s() const override { return robot_->world().plan().duration_s; }
  bool goal_error_m(double& out) const override;

  sim::SimRobot& robot() { return *robot_; }
  canopen::CanopenWheelBase& master() { return *master_; }

 private:
  ctrl::Vec3 velocity_mps() const override;
  InBase in_base_frame() const override;

  std::unique_ptr<sim::SimRobot> robot_;
  std::unique_ptr<PacedClock> paced_;
  std::unique_ptr<canopen::CanopenWheelBase> master_;
  std::unique_ptr<CanEmergencyStop> estop_;
};

// `sim.leader_trial`: a trial CSV (tools/data/FORMAT.md) as the simulated leader's path, read
// and resampled as the trainer's preprocessing does (tools/data: repeated frames dropped,
// 200 Hz cubic Hermite; gaps longer than its max_gap_s are not bridged), then smoothed and
// ramped in and out as hal/sim/recorded_leader.hpp describes. When gaps split the recording,
// the longest gap-free segment is played and `note` says which; nullopt with `error`
// ("<file>:<line>: ..." for a malformed row, "<file>: ..." otherwise) when it cannot be used.
std::optional<sim::RecordedLeader> load_leader_trial(const std::string& path,
                                                     const sim::RecordedLeaderConfig& config,
                                                     std::string& note, std::string& error);

sim::SimRobotConfig sim_robot_config(const Config& c);

}  // namespace tandem::app
