#include "hal/sim/sim_robot.hpp"

#include <cstdio>
#include <cstdlib>
#include <utility>

namespace tandem::sim {
namespace {

SimCanBusConfig seeded(SimCanBusConfig c, std::uint64_t seed) {
  c.seed = Rng::mix(seed, 0xCA17ULL);
  return c;
}

std::array<model::JointVector, hal::kArms> nominal_both() {
  return {nominal_arm_configuration(model::Arm::left),
          nominal_arm_configuration(model::Arm::right)};
}

// An invalid config or a wiring bug (more listeners or endpoints than the fixed capacities)
// cannot be recovered from and happens at start-up only; callers that take configs from files
// run validate() first and report the field themselves.
[[noreturn]] void wiring_failure(const char* what) {
  std::fprintf(stderr, "SimRobot: %s\n", what);
  std::abort();
}

}  // namespace

const char* validate(const SimRobotConfig& c) {
  if (c.physics_step_ns <= 0 || c.physics_step_ns > 5'000'000) {
    return "sim.physics_step_ns: expected 1 .. 5000000 (a substep of the 5 ms tick)";
  }
  if (const char* e = validate(c.arms)) return e;
  if (const char* e = validate(c.world)) return e;
  return nullptr;
}

TrialPlan SimRobot::make_plan(const SimRobotConfig& config, std::uint64_t seed, Task task) {
  return plan_trial(task, sample_style(seed, config.dyad), config.follower, seed);
}

SimRobot::SimRobot(const SimRobotConfig& config, std::uint64_t seed, Task task)
    : SimRobot(config, seed, make_plan(config, seed, task)) {}

SimRobot::SimRobot(const SimRobotConfig& config, std::uint64_t seed, const TrialPlan& plan)
    : SimRobot(config, seed, LeaderPath(plan), PathTag{}) {}

SimRobot::SimRobot(const SimRobotConfig& config, std::uint64_t seed, const RecordedLeader& path)
    : SimRobot(config, seed, LeaderPath(path), PathTag{}) {}

SimRobot::SimRobot(const SimRobotConfig& config, std::uint64_t seed, LeaderPath path, PathTag)
    : config_(config),
      clock_(config.physics_step_ns, config.start_ns),
      can_(clock_, seeded(config.can, seed)),
      arms_(clock_, config.arms, nominal_both()) {
  if (const char* e = validate(config)) wiring_failure(e);
  controller_ = can_.add_endpoint();
  if (controller_ == nullptr) wiring_failure("CAN network has no endpoint for the controller");
  std::array<const canopen::DriveEmulator*, model::kMecanumWheels> wheels{};
  for (std::size_t i = 0; i < drives_.size(); ++i) {
    SimCanBus::Endpoint* ep = can_.add_endpoint();
    if (ep == nullptr) wiring_failure("CAN network: too few endpoints for four drives (max_endpoints)");
    drives_[i] = std::make_unique<SimDriveNode>(*ep, config.node_ids[i], config.drive);
    wheels[i] = &drives_[i]->drive();
    if (!clock_.add_listener(drives_[i].get())) wiring_failure("SimClock listener table full");
  }
  world_ = std::make_unique<SimWorld>(config.world, arms_, wheels, std::move(path), config.start_ns);
  if (!clock_.add_listener(world_.get())) wiring_failure("SimClock listener table full");
}

std::uint64_t SimRobot::state_hash() const {
  StateHash h;
  h.add(clock_.now_ns());
  arms_.hash_into(h);
  world_->hash_into(h);
  for (const auto& d : drives_) {
    const canopen::DriveEmulator& e = d->drive();
    h.add(e.actual_velocity_radps());
    h.add(e.actual_position_rad());
    h.add(e.target_velocity_radps());
    h.add(static_cast<std::uint64_t>(e.state()));
    h.add(static_cast<std::uint64_t>(e.statusword()));
    h.add(e.counters().frames_in);
    h.add(e.counters().frames_out);
  }
  const SimCanBusStats& s = can_.stats();
  h.add(s.delivered);
  h.add(s.dropped_by_fault);
  h.add(s.corrupted);
  return h.value();
}

}  // namespace tandem::sim
