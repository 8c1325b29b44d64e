#include "app/sim/sim_backend.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "app/backend_registry.hpp"
#include "app/canopen_config.hpp"
#include "app/sim/socketcan_sim_arms.hpp"
#include "app/socketcan_backend.hpp"
#include "hal/sim/scripted_operator.hpp"
#include "tools/data/csv.hpp"
#include "tools/data/dataset.hpp"

namespace tandem::app {

PacedClock::PacedClock(sim::SimClock& sim) : sim_(sim), offset_ns_(wall_.now_ns() - sim.now_ns()) {}

std::int64_t PacedClock::now_ns() const { return wall_.now_ns() - offset_ns_; }

void PacedClock::sleep_until_ns(std::int64_t deadline_ns) {
  sim_.sleep_until_ns(deadline_ns);
  wall_.sleep_until_ns(deadline_ns + offset_ns_);
}

namespace {
// Which endpoint of the sim network is the controller's (the one the master sends on).
int controller_endpoint(sim::SimRobot& robot) {
  sim::SimCanBus& net = robot.can_network();
  for (int i = 0; i < net.endpoint_count(); ++i) {
    if (&net.endpoint(i) == &robot.controller_bus()) return i;
  }
  return -1;
}
}  // namespace

std::optional<sim::RecordedLeader> load_leader_trial(const std::string& path,
                                                     const sim::RecordedLeaderConfig& config,
                                                     std::string& note, std::string& error) {
  std::vector<data::GridSegment> segments;
  const double max_gap_s = data::PreprocessOptions{}.max_gap_s;
  try {
    segments = data::grid_segments(data::read_trial_csv(path), config.sample_period_s, max_gap_s);
  } catch (const data::DataError& e) {
    error = e.what();
    return std::nullopt;
  }
  if (segments.empty()) {
    error = path + ": fewer than 2 rows, expected a recorded trial";
    return std::nullopt;
  }
  std::size_t best = 0;
  for (std::size_t i = 1; i < segments.size(); ++i) {
    if (segments[i].positions_m.size() > segments[best].positions_m.size()) best = i;
  }
  const data::GridSegment& seg = segments[best];
  const double seg_s = static_cast<double>(seg.positions_m.size() - 1) * config.sample_period_s;
  char span[160];
  std::snprintf(span, sizeof span, "t_s %.3f .. %.3f (%.3f s)", seg.t0_s, seg.t0_s + seg_s, seg_s);
  note.clear();
  if (segments.size() > 1) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "%zu gap(s) longer than %.3f s split the recording into %zu segments",
                  segments.size() - 1, max_gap_s, segments.size());
    note = path + ": " + buf + "; the leader follows the longest, " + span;
  }
  std::string why;
  std::optional<sim::RecordedLeader> leader = sim::RecordedLeader::make(seg.positions_m, config, why);
  if (!leader) {
    const std::string which = segments.size() > 1 ? "longest gap-free segment, " + std::string(span) + ": " : "";
    error = path + ": " + which + why;
  }
  return leader;
}

sim::SimRobotConfig sim_robot_config(const Config& c) {
  sim::SimRobotConfig r;
  r.physics_step_ns = c.sim.substep_ns;
  for (std::size_t i = 0; i < r.node_ids.size(); ++i) {
    r.node_ids[i] = static_cast<std::uint8_t>(c.can.node_ids[i]);
  }
  r.world.geometry.base = c.control.geometry;
  r.world.geometry.gripper_offset_m = c.estimator.gripper_offset_m;
  return r;
}

SimBackend::SimBackend(const Config& c, sim::Task task, bool realtime,
                       const sim::RecordedLeader* leader)
    : robot_(leader != nullptr
                 ? std::make_unique<sim::SimRobot>(sim_robot_config(c), c.sim.seed, *leader)
                 : std::make_unique<sim::SimRobot>(sim_robot_config(c), c.sim.seed, task)) {
  if (realtime) paced_ = std::make_unique<PacedClock>(robot_->sim_clock());
  const canopen::MasterConfig mc = master_config(c);
  master_ = std::make_unique<canopen::CanopenWheelBase>(robot_->controller_bus(), loop_clock(), mc);
  sim::SimCanBus::InjectionPort* port =
      robot_->can_network().make_injection_port(controller_endpoint(*robot_));
  if (port == nullptr) {
    // A wiring bug, not a config error: the robot always has a controller endpoint and this is
    // the only port. Without it the watchdog would have no stop path, so refuse to run.
    std::fprintf(stderr, "sim backend: no CAN injection port for the watchdog stop\n");
    std::abort();
  }
  estop_ = std::make_unique<CanEmergencyStop>(*port, mc);
}

hal::Clock& SimBackend::loop_clock() {
  if (paced_) return *paced_;
  return robot_->clock();
}

void SimBackend::shutdown() {
  // Drives off, then NMT stop; a few periods of simulated time let the frames arrive.
  const hal::WheelCommand off;  // zero velocities, disable
  hal::Clock& clock = loop_clock();
  for (int i = 0; i < 4; ++i) {
    master_->write(off);
    clock.sleep_until_ns(clock.now_ns() + master_->config().sync_period_ns);
  }
  master_->send_nmt_stop_all();
  clock.sleep_until_ns(clock.now_ns() + master_->config().sync_period_ns);
}

std::unique_ptr<hal::OperatorInput> SimBackend::scripted_operator(const OperatorConfig& config) {
  return std::make_unique<sim::ScriptedOperator>(
      loop_clock(), static_cast<std::int64_t>(std::llround(config.arm_at_s * 1e9)),
      static_cast<std::int64_t>(std::llround(config.disarm_at_s * 1e9)));
}

bool SimBackend::goal_error_m(double& out) const {
  out = robot_->world().goal_error_m();
  return true;
}

ctrl::Vec3 SimBackend::velocity_mps() const {
  const sim::TablePose intent = robot_->world().human_intent();
  return {intent.vx_mps, intent.vy_mps, intent.vz_mps};
}

ReferenceVelocity::InBase SimBackend::in_base_frame() const {
  const sim::SimWorld::InBase t = robot_->world().intent_in_base_frame();
  InBase r;
  r.x_m = t.x_m;
  r.y_m = t.y_m;
  r.vx_mps = t.vx_mps;
  r.vy_mps = t.vy_mps;
  return r;
}

InteractionTruth SimBackend::truth() const {
  const sim::SimWorld& w = robot_->world();
  const sim::TablePose intent = w.human_intent();
  const Eigen::Vector3d at_centre = w.base_point_velocity_mps(w.table().position_m);
  const sim::PlanarPose& b = w.base_pose();
  const Eigen::Vector3d origin = w.base_point_velocity_mps(Eigen::Vector3d(b.x_m, b.y_m, 0.0));
  InteractionTruth t;
  t.elapsed_s = w.elapsed_s();
  t.human_power_w = w.human_power_w();
  t.human_force_z_n = w.human_force_n().z();
  t.intent_vx_mps = intent.vx_mps;
  t.intent_vy_mps = intent.vy_mps;
  t.robot_vx_mps = at_centre.x();
  t.robot_vy_mps = at_centre.y();
  t.base_vx_mps = origin.x();
  t.base_vy_mps = origin.y();
  t.goal_error_m = w.goal_error_m();
  t.goal_yaw_error_rad = w.goal_yaw_error_rad();
  return t;
}

est::Sample SimBackend::intent_ahead(double ahead_s) const {
  const sim::SimWorld& w = robot_->world();
  const sim::TablePose p = w.human_intent_at(w.elapsed_s() + ahead_s);
  return {static_cast<float>(p.vx_mps),  static_cast<float>(p.vy_mps),
          static_cast<float>(p.vz_mps),  static_cast<float>(p.ax_mps2),
          static_cast<float>(p.ay_mps2), static_cast<float>(p.az_mps2)};
}

namespace {

void check_sim_config(const Config& c, std::vector<std::string>& errors) {
  sim::Task task{};
  if (sim::parse_task(c.sim.task, task)) return;
  const std::string names = sim::task_names();
  errors.push_back(c.source + ": 'sim.task': expected one of " + names + ", got \"" + c.sim.task +
                   "\"");
}

}  // namespace

std::unique_ptr<RobotBackend> make_sim_backend(const Config& c, bool realtime, std::string& error) {
  sim::Task task{};
  if (!sim::parse_task(c.sim.task, task)) {
    error = c.source + ": 'sim.task': unknown task \"" + c.sim.task + "\"";
    return nullptr;
  }
  const sim::SimRobotConfig rc = sim_robot_config(c);
  if (const char* e = sim::validate(rc)) {
    error = c.source + ": simulated robot: " + e;
    return nullptr;
  }
  if (c.sim.leader_trial.empty()) return std::make_unique<SimBackend>(c, task, realtime);
  std::string note;
  const std::optional<sim::RecordedLeader> leader =
      load_leader_trial(c.sim.leader_trial, sim::RecordedLeaderConfig{}, note, error);
  if (!leader) {
    error = c.source + ": 'sim.leader_trial': " + error;
    return nullptr;
  }
  if (!note.empty()) std::fprintf(stderr, "tandem: %s\n", note.c_str());
  return std::make_unique<SimBackend>(c, task, realtime, &*leader);
}

void register_sim_backends() {
  register_socketcan_sim_backend();  // with arms.source: simulated
  register_backend({Backend::sim, make_sim_backend, check_sim_config});
}

}  // namespace tandem::app
