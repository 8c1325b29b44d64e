#pragma once
#include <memory>
#include <optional>
#include <string>

#include "app/backend.hpp"
#include "app/can_estop.hpp"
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
  InteractionTruth truth() const override;
  est::Sample intent_ahead(double ahead_s) const override;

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

// The lockstep (or wall-paced) simulated robot in the firmware process; nullptr with `error`
// naming the key when the config does not fit.
std::unique_ptr<RobotBackend> make_sim_backend(const Config& c, bool realtime, std::string& error);
// `tandem-sim` and the tests: the real backend (socketcan, with arms.source: simulated too:
// app/sim/socketcan_sim_arms.hpp) and the simulated one (sim).
void register_sim_backends();

}  // namespace tandem::app
