#include "hal/sim/sim_arms.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace tandem::sim {
namespace {

bool finite_array(const hal::JointArray& a) {
  return std::all_of(a.begin(), a.end(), [](double v) { return std::isfinite(v); });
}
bool non_negative(const hal::JointArray& a) {
  return std::all_of(a.begin(), a.end(), [](double v) { return std::isfinite(v) && v >= 0.0; });
}

}  // namespace

const char* validate(const SimArmsConfig& c) {
  for (double v : c.inertia_kgm2) {
    if (!(std::isfinite(v) && v > 0.0)) return "arms.inertia_kgm2: expected 7 finite values > 0";
  }
  if (!non_negative(c.viscous_nms_per_rad)) return "arms.viscous_nms_per_rad: expected 7 values >= 0";
  if (!(std::isfinite(c.setpoint_time_constant_s) && c.setpoint_time_constant_s >= 0.0)) {
    return "arms.setpoint_time_constant_s: expected a finite value >= 0";
  }
  if (!non_negative(c.hold_stiffness_nm_per_rad)) return "arms.hold_stiffness_nm_per_rad: expected 7 values >= 0";
  if (!non_negative(c.hold_damping_nms_per_rad)) return "arms.hold_damping_nms_per_rad: expected 7 values >= 0";
  return nullptr;
}

SimArms::SimArms(const hal::Clock& clock, const SimArmsConfig& config,
                 const std::array<model::JointVector, hal::kArms>& initial_q)
    : clock_(clock), config_(config) {
  for (std::size_t a = 0; a < arm_.size(); ++a) {
    ArmState& s = arm_[a];
    s.q = initial_q[a];
    s.qd.setZero();
    s.q_ref = s.q;
    s.q_set = s.q;
    s.stiffness = model::to_joint_vector(config.hold_stiffness_nm_per_rad);
    s.damping = model::to_joint_vector(config.hold_damping_nms_per_rad);
    s.tau_imp.setZero();
  }
}

void SimArms::fill(const ArmState& a, hal::JointState& out) const {
  out.stamp_ns = clock_.now_ns();
  for (int j = 0; j < hal::kJointsPerArm; ++j) {
    const auto k = static_cast<std::size_t>(j);
    out.position_rad[k] = a.q(j);
    out.velocity_radps[k] = a.qd(j);
    out.effort_nm[k] = a.tau_imp(j);
  }
  if (a.nan_joint >= 0 && a.nan_joint < hal::kJointsPerArm) {
    out.position_rad[static_cast<std::size_t>(a.nan_joint)] = std::numeric_limits<double>::quiet_NaN();
  }
  if (a.frozen_joint >= 0 && a.frozen_joint < hal::kJointsPerArm) {
    out.position_rad[static_cast<std::size_t>(a.frozen_joint)] = a.frozen_position_rad;
    out.velocity_radps[static_cast<std::size_t>(a.frozen_joint)] = 0.0;
  }
}

void SimArms::set_frozen_encoder(int arm, int joint) {
  ArmState& a = arm_[idx(arm)];
  a.frozen_joint = joint >= 0 && joint < hal::kJointsPerArm ? joint : -1;
  if (a.frozen_joint >= 0) a.frozen_position_rad = a.q(a.frozen_joint);
}

hal::Status SimArms::read(int arm, hal::JointState& out) {
  if (arm < 0 || arm >= hal::kArms) return hal::Status::invalid_arg;
  const ArmState& a = arm_[idx(arm)];
  if (a.read_fails) return hal::Status::failed;
  if (a.stale) {
    out = a.frozen;
    return hal::Status::stale;
  }
  fill(a, out);
  return hal::Status::ok;
}

hal::Status SimArms::write(int arm, const hal::JointCommand& cmd) {
  if (arm < 0 || arm >= hal::kArms) return hal::Status::invalid_arg;
  if (!finite_array(cmd.position_rad) || !non_negative(cmd.stiffness_nm_per_rad) ||
      !non_negative(cmd.damping_nms_per_rad)) {
    return hal::Status::invalid_arg;  // the previous command stays in force
  }
  ArmState& a = arm_[idx(arm)];
  // The robot clamps set-points to its joint limits; so do we.
  a.q_set = model::clamp_to_position_limits(model::to_joint_vector(cmd.position_rad),
                                            model::baxter_joint_limits());
  a.stiffness = model::to_joint_vector(cmd.stiffness_nm_per_rad);
  a.damping = model::to_joint_vector(cmd.damping_nms_per_rad);
  ++a.writes;
  return hal::Status::ok;
}

void SimArms::step(double dt_s,
                   const std::array<model::JointVector, hal::kArms>& external_torque_nm) {
  const model::JointLimits& lim = model::baxter_joint_limits();
  // Exact discretisation of the first-order lag, so any substep length is stable.
  const double alpha = config_.setpoint_time_constant_s > 0.0
                           ? 1.0 - std::exp(-dt_s / config_.setpoint_time_constant_s)
                           : 1.0;
  for (std::size_t a = 0; a < arm_.size(); ++a) {
    ArmState& s = arm_[a];
    s.q_ref += alpha * (s.q_set - s.q_ref);
    for (int j = 0; j < hal::kJointsPerArm; ++j) {
      const auto k = static_cast<std::size_t>(j);
      const double tau = std::clamp(s.stiffness(j) * (s.q_ref(j) - s.q(j)) - s.damping(j) * s.qd(j),
                                    -lim.effort_nm[k], lim.effort_nm[k]);
      const double acc = (tau + external_torque_nm[a](j) -
                          config_.viscous_nms_per_rad[k] * s.qd(j)) /
                         config_.inertia_kgm2[k];
      // Semi-implicit Euler: velocity first, then position with the new velocity.
      s.qd(j) = std::clamp(s.qd(j) + acc * dt_s, -lim.velocity_radps[k], lim.velocity_radps[k]);
      s.q(j) += s.qd(j) * dt_s;
      if (s.q(j) < lim.lower_rad[k]) {
        s.q(j) = lim.lower_rad[k];
        s.qd(j) = std::max(s.qd(j), 0.0);
      } else if (s.q(j) > lim.upper_rad[k]) {
        s.q(j) = lim.upper_rad[k];
        s.qd(j) = std::min(s.qd(j), 0.0);
      }
      // Report the torque at the state a read() now returns, not the one before the step.
      s.tau_imp(j) = std::clamp(s.stiffness(j) * (s.q_ref(j) - s.q(j)) - s.damping(j) * s.qd(j),
                                -lim.effort_nm[k], lim.effort_nm[k]);
    }
  }
}

void SimArms::set_stale_fault(int arm, bool on) {
  ArmState& a = arm_[idx(arm)];
  if (on && !a.stale) fill(a, a.frozen);
  a.stale = on;
}

void SimArms::clear_faults() {
  for (ArmState& a : arm_) {
    a.nan_joint = -1;
    a.frozen_joint = -1;
    a.read_fails = false;
    a.stale = false;
  }
}

void SimArms::hash_into(StateHash& h) const {
  for (const ArmState& a : arm_) {
    for (const model::JointVector* v :
         {&a.q, &a.qd, &a.q_ref, &a.q_set, &a.stiffness, &a.damping}) {
      for (int j = 0; j < hal::kJointsPerArm; ++j) h.add((*v)(j));
    }
    h.add(a.writes);
  }
}

}  // namespace tandem::sim
