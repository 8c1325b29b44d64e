#pragma once
// The whole simulated robot, built from one config + seed + task: lockstep clock, in-memory CAN
// network with four emulated CiA 402 wheel drives, two arms, and the world (base, table, human
// leader). The controller gets the same three HAL seams it gets on hardware: clock(), arms()
// and controller_bus() (for a canopen::CanopenWheelBase). Everything else is ground truth and
// fault injection for tests.
//
// Clock substeps (physics_step_ns, default 0.5 ms = 10 per 200 Hz tick) advance, in this order:
// the four drive nodes (they consume the frames due by then), then the world.
#include <array>
#include <cstdint>
#include <memory>

#include "hal/canopen/drive_emulator.hpp"
#include "hal/sim/dyad_motion.hpp"
#include "hal/sim/sim_arms.hpp"
#include "hal/sim/sim_can_bus.hpp"
#include "hal/sim/sim_clock.hpp"
#include "hal/sim/sim_drive_node.hpp"
#include "hal/sim/sim_world.hpp"

namespace tandem::sim {

struct SimRobotConfig {
  std::int64_t physics_step_ns = 500'000;
  std::int64_t start_ns = 0;
  SimArmsConfig arms{};
  WorldConfig world{};
  SimCanBusConfig can{};  // its seed is replaced by one derived from the robot's seed
  canopen::DriveParams drive{};
  std::array<std::uint8_t, model::kMecanumWheels> node_ids{1, 2, 3, 4};  // FL FR RL RR
  Follower follower = Follower::sighted;
  int dyad = 0;  // which dyad style (sample_style) the human has
};

// Returns nullptr when usable, else "field: expected ..." (a string literal).
const char* validate(const SimRobotConfig& config);

class SimRobot {
 public:
  // The human follows plan_trial(task, sample_style(seed, dyad), follower, seed).
  // An invalid config aborts with the validate() message (validate first to report it).
  SimRobot(const SimRobotConfig& config, std::uint64_t seed, Task task);
  // The human follows the given plan (tests: a plan without moves is a human standing still).
  SimRobot(const SimRobotConfig& config, std::uint64_t seed, const TrialPlan& plan);
  // The human leads along a recorded path (hal/sim/recorded_leader.hpp).
  SimRobot(const SimRobotConfig& config, std::uint64_t seed, const RecordedLeader& path);
  SimRobot(const SimRobot&) = delete;
  SimRobot& operator=(const SimRobot&) = delete;

  // --- what the controller sees ------------------------------------------------------------
  hal::Clock& clock() { return clock_; }
  hal::ArmJoints& arms() { return arms_; }
  hal::CanBus& controller_bus() { return *controller_; }

  // --- simulation side ---------------------------------------------------------------------
  SimClock& sim_clock() { return clock_; }
  SimArms& sim_arms() { return arms_; }
  const SimArms& sim_arms() const { return arms_; }
  SimCanBus& can_network() { return can_; }
  SimDriveNode& drive(int wheel) { return *drives_[static_cast<std::size_t>(wheel)]; }
  const SimDriveNode& drive(int wheel) const { return *drives_[static_cast<std::size_t>(wheel)]; }
  SimWorld& world() { return *world_; }
  const SimWorld& world() const { return *world_; }
  const SimRobotConfig& config() const { return config_; }

  // Hash of the full simulated state (time, arms, table, human, base, drives, CAN counters).
  std::uint64_t state_hash() const;

 private:
  static TrialPlan make_plan(const SimRobotConfig& config, std::uint64_t seed, Task task);
  struct PathTag {};
  SimRobot(const SimRobotConfig& config, std::uint64_t seed, LeaderPath path, PathTag);

  SimRobotConfig config_;
  SimClock clock_;
  SimCanBus can_;
  SimCanBus::Endpoint* controller_ = nullptr;
  std::array<std::unique_ptr<SimDriveNode>, model::kMecanumWheels> drives_;
  SimArms arms_;
  std::unique_ptr<SimWorld> world_;
};

}  // namespace tandem::sim
