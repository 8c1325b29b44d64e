#include "hal/sim/joint_plant.hpp"

#include <algorithm>
#include <cmath>

#include "hal/sim/sim_world.hpp"
#include "model/baxter_dynamics.hpp"

namespace tandem::sim {
namespace {

bool finite_non_negative(double v) {
  return std::isfinite(v) && v >= 0.0;
}
bool positive(double v) {
  return std::isfinite(v) && v > 0.0;
}

}  // namespace

double PushProfile::share(double t_s) const {
  if (t_s <= start_s || t_s >= stop_s) return 0.0;
  if (ramp_s <= 0.0) return 1.0;
  const double up = (t_s - start_s) / ramp_s;
  const double down = (stop_s - t_s) / ramp_s;
  return std::min(1.0, std::min(up, down));
}

const char* validate(const PushProfile& p) {
  for (double f : p.force_n) {
    if (!std::isfinite(f)) return "push.force_n: expected finite newtons";
  }
  if (!finite_non_negative(p.start_s)) return "push.start_s: expected seconds >= 0";
  if (!std::isfinite(p.stop_s) || (p.enabled() && p.stop_s <= p.start_s))
    return "push.stop_s: expected seconds > start_s";
  if (!finite_non_negative(p.ramp_s)) return "push.ramp_s: expected seconds >= 0";
  return nullptr;
}

JointPlant::JointPlant(const JointPlantConfig& config, const Joints& joints)
    : config_(config), joints_(joints) {}

void JointPlant::set_position_rad(const model::JointVector& q) {
  for (int j = 0; j < hal::kJointsPerArm; ++j) {
    const auto jj = static_cast<std::size_t>(j);
    joints_[jj]->set_joint_position_rad(config_.polarity[jj] * q(j));
  }
  q_ = q;
}

void JointPlant::read() {
  for (int j = 0; j < hal::kJointsPerArm; ++j) {
    const auto jj = static_cast<std::size_t>(j);
    q_(j) = config_.polarity[jj] * joints_[jj]->actual_position_rad();
    qd_(j) = config_.polarity[jj] * joints_[jj]->actual_velocity_radps();
  }
}

void JointPlant::step(double t_s) {
  read();
  // Gravity's own torque on the joints is minus the torque that holds the arm (the gradient of
  // the potential energy): it pulls the arm down.
  tau_ext_ =
      -model::gravity_torque_nm(config_.arm, q_, config_.payload_kg, config_.gripper_offset_m);
  model::ArmPose pose;
  model::Jacobian6x7 jac;
  model::gripper_pose_and_jacobian(config_.arm, q_, config_.gripper_offset_m, pose, jac);
  gripper_m_ = pose.position_m;
  const double share = config_.push.share(t_s);
  force_n_ = Eigen::Vector3d(share * config_.push.force_n[0], share * config_.push.force_n[1],
                             share * config_.push.force_n[2]);
  if (share > 0.0) tau_ext_ += jac.topRows<3>().transpose() * force_n_;
  tau_ext_ += tau_world_;
  for (int j = 0; j < hal::kJointsPerArm; ++j) {
    const auto jj = static_cast<std::size_t>(j);
    const double tau = tau_ext_(j);
    // A non-finite torque (a model fed a NaN angle) would poison the joint for good: none.
    joints_[jj]->set_joint_external_torque_nm(std::isfinite(tau) ? config_.polarity[jj] * tau
                                                                 : 0.0);
  }
}

JointDriveSimConfig default_joint_drive_sim_config() {
  JointDriveSimConfig c;
  c.initial_q = {nominal_arm_configuration(model::Arm::left),
                 nominal_arm_configuration(model::Arm::right)};
  return c;
}

bool JointDriveSim::validate(const std::vector<JointBusSpec>& buses,
                             const JointDriveSimConfig& config, std::string& error) {
  constexpr int kJ = hal::kJointsPerArm;
  if (buses.empty() || buses.size() > 2) {
    error = "--joint-bus: expected one or two buses (7 ids = one arm, 14 = both arms)";
    return false;
  }
  std::size_t total = 0;
  for (const JointBusSpec& b : buses) {
    const std::string name = "--joint-bus " + b.name;
    if (b.node_ids.size() != 7 && b.node_ids.size() != 14) {
      error = name + ": expected 7 node ids (one arm) or 14 (both arms), got " +
              std::to_string(b.node_ids.size());
      return false;
    }
    total += b.node_ids.size();
  }
  if (config.first_arm != 0 && (config.first_arm != 1 || total != 7)) {
    error = "--joint-arm right: expected one arm of 7 ids (the right arm alone), got " +
            std::to_string(total) + " ids";
    return false;
  }
  if (total > 14) {
    error = "--joint-bus: expected two arms of 7 joints at most, got " + std::to_string(total) +
            " ids (14 ids on one interface already are both arms)";
    return false;
  }
  // Ids are per bus: two specs of the same name share its id space.
  for (std::size_t a = 0; a < buses.size(); ++a) {
    for (std::size_t b = a; b < buses.size(); ++b) {
      if (buses[a].name != buses[b].name) continue;
      for (std::size_t i = 0; i < buses[a].node_ids.size(); ++i) {
        const std::uint8_t id = buses[a].node_ids[i];
        if (id < 1 || id > canopen::kMaxNodeId) {
          error = "--joint-bus " + buses[a].name + ": expected node ids 1..127, got " +
                  std::to_string(id);
          return false;
        }
        for (std::size_t k = (a == b ? i + 1 : 0); k < buses[b].node_ids.size(); ++k) {
          if (buses[b].node_ids[k] == id) {
            error = "--joint-bus " + buses[b].name + ": node id " + std::to_string(id) +
                    " twice on one bus";
            return false;
          }
        }
      }
    }
  }
  for (int j = 0; j < kJ; ++j) {
    const auto jj = static_cast<std::size_t>(j);
    if (!positive(config.inertia_kgm2[jj]) ||
        !finite_non_negative(config.viscous_nms_per_rad[jj]) ||
        !positive(config.rated_torque_nm[jj])) {
      error = "joint " + std::to_string(j) +
              ": expected inertia_kgm2 > 0, viscous_nms_per_rad >= 0, rated_torque_nm > 0";
      return false;
    }
  }
  if (const char* e = sim::validate(config.push)) {
    error = std::string("--push: ") + e;
    return false;
  }
  if (config.plant_step_ns <= 0) {
    error = "plant_step_ns: expected > 0";
    return false;
  }
  return true;
}

std::unique_ptr<JointDriveSim> JointDriveSim::create(const std::vector<JointBusSpec>& buses,
                                                     const JointDriveSimConfig& config,
                                                     std::string& error) {
  constexpr int kJ = hal::kJointsPerArm;
  if (!validate(buses, config, error)) return nullptr;
  std::size_t total = 0;
  for (const JointBusSpec& b : buses) {
    if (b.bus == nullptr) {
      error = "--joint-bus " + b.name + ": no bus";
      return nullptr;
    }
    total += b.node_ids.size();
  }

  std::unique_ptr<JointDriveSim> sim(new JointDriveSim());
  sim->plant_step_ns_ = config.plant_step_ns;
  sim->first_arm_ = config.first_arm;
  sim->drives_.reserve(total);
  int arm = config.first_arm;
  for (const JointBusSpec& b : buses) {
    for (std::size_t i = 0; i < b.node_ids.size(); ++i) {
      const int joint = static_cast<int>(i) % kJ;
      const auto jj = static_cast<std::size_t>(joint);
      canopen::DriveParams p = config.drive;
      p.kind = canopen::DriveKind::joint;
      p.joint_inertia_kgm2 = config.inertia_kgm2[jj];
      p.joint_viscous_nms_per_rad = config.viscous_nms_per_rad[jj];
      p.joint_units.rated_torque_nm = config.rated_torque_nm[jj];
      Slot s;
      s.drive = std::make_unique<canopen::DriveEmulator>(b.node_ids[i], *b.bus, p);
      s.bus = b.bus;
      s.name = b.name;
      s.arm = arm + static_cast<int>(i) / kJ;
      s.polarity = config.polarity[static_cast<std::size_t>(s.arm)][jj];
      sim->drives_.push_back(std::move(s));
    }
    arm += static_cast<int>(b.node_ids.size()) / kJ;
  }
  for (int a = config.first_arm; a < arm; ++a) {
    const auto aa = static_cast<std::size_t>(a);
    const auto slot0 = static_cast<std::size_t>(a - config.first_arm) * kJ;
    JointPlantConfig pc;
    pc.arm = static_cast<model::Arm>(a);
    pc.gripper_offset_m = config.gripper_offset_m;
    pc.payload_kg = config.payload_kg;
    pc.polarity = config.polarity[aa];
    pc.push = config.push;
    JointPlant::Joints joints{};
    for (int j = 0; j < kJ; ++j)
      joints[static_cast<std::size_t>(j)] =
          sim->drives_[slot0 + static_cast<std::size_t>(j)].drive.get();
    sim->plants_.push_back(std::make_unique<JointPlant>(pc, joints));
    sim->plants_.back()->set_position_rad(config.initial_q[aa]);
  }
  return sim;
}

void JointDriveSim::on_frame(const hal::CanBus& from, const hal::CanFrame& f, std::int64_t now_ns) {
  advance_to(now_ns);
  for (Slot& s : drives_) {
    if (s.bus == &from) s.drive->on_frame(f, now_ns);
  }
}

void JointDriveSim::advance_to(std::int64_t now_ns) {
  while (next_plant_ns_ <= now_ns) {
    for (Slot& s : drives_) s.drive->advance_to(next_plant_ns_);
    if (world_ != nullptr) {
      for (auto& p : plants_) p->read();
      world_->advance_to(next_plant_ns_);
    }
    if (enabled_at_ns_ < 0 && all_enabled()) enabled_at_ns_ = next_plant_ns_;
    const double push_t_s =
        enabled_at_ns_ < 0 ? -1.0 : static_cast<double>(next_plant_ns_ - enabled_at_ns_) * 1e-9;
    for (auto& p : plants_) p->step(push_t_s);
    next_plant_ns_ += plant_step_ns_;
  }
  for (Slot& s : drives_) s.drive->advance_to(now_ns);
}

bool JointDriveSim::all_enabled() const {
  return std::all_of(drives_.begin(), drives_.end(), [](const Slot& s) {
    return s.drive->state() == canopen::DriveState::operation_enabled;
  });
}

double JointDriveSim::drive_position_rad(int i) const {
  const Slot& s = drives_[static_cast<std::size_t>(i)];
  return s.polarity * s.drive->actual_position_rad();
}

}  // namespace tandem::sim

namespace tandem::sim {

bool JointDriveSim::attach_world(SimClock::Listener* world, std::string& error) {
  if (world != nullptr && (arm_count() != hal::kArms || first_arm_ != 0)) {
    error =
        "a world (table and human) needs both arms in one process: expected 14 joint ids, "
        "got " +
        std::to_string(arm_count() * hal::kJointsPerArm);
    return false;
  }
  world_ = world;
  return true;
}

const model::JointVector& JointDriveSim::position_rad(int arm) const {
  return plants_[static_cast<std::size_t>(arm - first_arm_)]->position_rad();
}

const model::JointVector& JointDriveSim::velocity_radps(int arm) const {
  return plants_[static_cast<std::size_t>(arm - first_arm_)]->velocity_radps();
}

void JointDriveSim::step(double /*dt_s*/,
                         const std::array<model::JointVector, hal::kArms>& external_torque_nm) {
  for (int a = 0; a < arm_count(); ++a) {
    plants_[static_cast<std::size_t>(a)]->set_world_torque_nm(
        external_torque_nm[static_cast<std::size_t>(a + first_arm_)]);
  }
}

}  // namespace tandem::sim
