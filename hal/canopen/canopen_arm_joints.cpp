#include "hal/canopen/canopen_arm_joints.hpp"

#include <algorithm>
#include <cmath>

namespace tandem::canopen {

BusConfig CanopenArmJoints::arm_bus_config(const ArmJointsConfig& c, bool shared, int arm) {
  BusConfig b = c.bus;
  b.profile =
      c.mode == JointMode::torque ? DriveProfile::joint_torque : DriveProfile::joint_position;
  b.config_name = "ArmJointsConfig";
  b.drives = 0;
  const int first_arm = shared ? 0 : arm;
  const int last_arm = shared ? hal::kArms - 1 : arm;
  for (int a = first_arm; a <= last_arm; ++a) {
    for (int j = 0; j < hal::kJointsPerArm; ++j) {
      const auto i = static_cast<std::size_t>(b.drives++);
      b.node_ids[i] = c.node_ids[static_cast<std::size_t>(a)][static_cast<std::size_t>(j)];
      b.max_torque_per_mille[i] =
          c.max_torque_per_mille[static_cast<std::size_t>(a)][static_cast<std::size_t>(j)];
    }
  }
  // Messages name "CANopen node n (left arm joint j)"; on a shared bus j counts 0..13.
  b.role = shared ? "arm joint" : (arm == 0 ? "left arm joint" : "right arm joint");
  return b;
}

CanopenArmJoints::CanopenArmJoints(hal::CanBus& left, hal::CanBus* right, hal::Clock& clock,
                                   const ArmJointsConfig& config)
    : shared_(right == nullptr || right == &left),
      clock_(clock),
      config_(config),
      masters_{{Cia402Master(left, clock, arm_bus_config(config, shared_, 0)),
                Cia402Master(shared_ ? left : *right, clock, arm_bus_config(config, shared_, 1))}},
      units_(config.units) {
}  // shared: the second master is never started (both arms are the first's)

bool CanopenArmJoints::started() const {
  return masters_[0].started() && (shared_ || masters_[1].started());
}

bool CanopenArmJoints::start(std::string& error) {
  for (int a = 0; a < hal::kArms; ++a) {
    for (int j = 0; j < hal::kJointsPerArm; ++j) {
      const char* why =
          validate(config_.units[static_cast<std::size_t>(a)][static_cast<std::size_t>(j)]);
      if (why != nullptr) {
        error =
            "ArmJointsConfig.units[" + std::to_string(a) + "][" + std::to_string(j) + "]." + why;
        return false;
      }
    }
  }
  for (int m = 0; m < (shared_ ? 1 : hal::kArms); ++m) {
    if (!masters_[static_cast<std::size_t>(m)].start(error)) return false;
  }
  units_ = config_.units;
  for (int a = 0; a < hal::kArms; ++a) {
    for (int j = 0; j < hal::kJointsPerArm; ++j) {
      const std::uint32_t mnm = masters_[bus_of(a)].rated_torque_mnm(first_drive(a) + j);
      units_[static_cast<std::size_t>(a)][static_cast<std::size_t>(j)].rated_torque_nm =
          static_cast<double>(mnm) * 1e-3;
    }
  }
  return true;
}

hal::Status CanopenArmJoints::read(int arm, hal::JointState& out) {
  if (arm < 0 || arm >= hal::kArms) return hal::Status::invalid_arg;
  Cia402Master& m = masters_[bus_of(arm)];
  m.poll();
  const std::int64_t now = clock_.now_ns();
  const auto a = static_cast<std::size_t>(arm);
  hal::Status status = m.bus_ok() ? hal::Status::ok : hal::Status::failed;
  out.stamp_ns = now;
  out.drives_reported = true;
  for (int j = 0; j < hal::kJointsPerArm; ++j) {
    const auto k = static_cast<std::size_t>(j);
    const int d = first_drive(arm) + j;
    const DriveReading& r = m.reading(d);
    const JointDriveUnits& u = units_[a][k];
    out.stamp_ns = std::min(out.stamp_ns, r.tpdo1_seen ? r.last_tpdo1_ns : 0);
    out.position_rad[k] = position_rad(u, r.position);
    out.velocity_radps[k] = velocity_radps(u, r.velocity);
    const bool measured = r.tpdo2_since_power_change();
    torque_measured_[a][k] = measured;
    out.effort_nm[k] = measured ? torque_nm(u, r.torque) : 0.0;
    hal::Status s = m.status(d, now, status_[a][k]);
    out.drive[k] = status_[a][k];
    // No torque actual since the power change for longer than a TPDO1 may be missing: as stale
    // as a missing TPDO1 (the monitor's effort check would otherwise look at 0 for good).
    if (!measured && s == hal::Status::ok && now - r.power_change_ns > m.config().tpdo_stale_ns) {
      s = hal::Status::stale;
    }
    if (s == hal::Status::failed) {
      status = hal::Status::failed;
    } else if (s == hal::Status::stale && status == hal::Status::ok) {
      status = hal::Status::stale;
    }
  }
  return status;
}

hal::Status CanopenArmJoints::write(int arm, const hal::JointCommand& cmd) {
  if (arm < 0 || arm >= hal::kArms) return hal::Status::invalid_arg;
  Cia402Master& m = masters_[bus_of(arm)];
  if (!m.started()) return hal::Status::failed;
  const std::int64_t now = clock_.now_ns();
  const auto a = static_cast<std::size_t>(arm);
  hal::Status status = hal::Status::ok;
  int failures = 0;
  for (int j = 0; j < hal::kJointsPerArm; ++j) {
    const auto k = static_cast<std::size_t>(j);
    const int d = first_drive(arm) + j;
    const DriveReading& r = m.reading(d);
    const JointDriveUnits& u = units_[a][k];
    const std::uint16_t c = m.controlword(d, request_, now);
    const bool enabled = m.enabled(d, request_);
    std::int32_t target = 0;
    if (config_.mode == JointMode::torque) {
      // The torque is sent from the moment enable is requested, not only once the drive reports
      // operation enabled: a drive applies its latched target on the cycle it enables (and
      // releases its brake), so a zero there lets the arm fall for as long as the statusword
      // takes to come back (seen in the HIL under TCG: 0.1 s of free fall, 7 rad/s).
      const bool loading = request_ == hal::DriveRequest::enable && r.tpdo1_seen;
      if (loading) {
        const double q = position_rad(u, r.position);
        const double qd = velocity_radps(u, r.velocity);
        const double tau = cmd.stiffness_nm_per_rad[k] * (cmd.position_rad[k] - q) -
                           cmd.damping_nms_per_rad[k] * qd + gravity_nm_[a][k];
        if (std::isfinite(tau)) {
          bool cut = false;
          const auto limit = static_cast<std::int16_t>(
              std::min<std::uint16_t>(config_.max_torque_per_mille[a][k], 32767));
          target = torque_per_mille(u, tau, limit, &cut);
          if (cut) ++counters_.torque_saturations;
        } else {
          ++counters_.invalid_commands;
          status = hal::Status::invalid_arg;
        }
      }
    } else {
      target = r.position;  // hold where it is until enabled with a finite set-point
      if (enabled && std::isfinite(cmd.position_rad[k])) {
        target = position_increments(u, cmd.position_rad[k]);
      } else if (enabled) {
        ++counters_.invalid_commands;
        status = hal::Status::invalid_arg;
      }
    }
    if (!m.send_target(d, c, target)) ++failures;
  }
  // A shared bus gets one SYNC per tick, after both arms' RPDOs.
  if ((!shared_ || arm == hal::kArms - 1) && !m.end_cycle(now)) ++failures;
  return failures > 0 ? hal::Status::failed : status;
}

}  // namespace tandem::canopen
