#include "control/arm_lift.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace tandem::ctrl {
namespace {

// Damping of the least-squares step: keeps the step bounded near a singular pose, far below
// the arms' manipulability in the carry pose (smallest singular value ~0.3 m/rad).
constexpr double kDampingSq = 1e-4;
// A load is there once the arms have felt half their share either way since the start pose (a
// person lifting faster than the hold follows pulls the force negative: -43 N in lift_forward
// seed 5). While the force is within a quarter of it of zero the lift stands still: with nothing
// on the grippers the force term would raise the hold, the unloaded arm would follow it, and so
// on to max_lift. A quarter second of that is a lost load, which must be felt again; a force
// crossing zero in a fast lift is not. An effort bias of half the share on an unloaded arm would
// still engage it: the share must be measured on the robot (config/robot.yaml).
constexpr double kEngageFraction = 0.5;
constexpr double kLoadLostFraction = 0.25;
constexpr int kLostTicks = 50;
// How fast the hold is brought back inside the deflection band (m/s): 1 mm per tick.
constexpr double kBandRateMps = 0.2;
// The fastest the hold moves (m/s): above what the force term asked in the motion model's fastest
// lift (1.6 m/s, lift_forward seed 5), and a one-tick spike of the effort reading moves it 10 mm,
// not the band's 0.1 m.
constexpr double kMaxRateMps = 2.0;

bool force_known(const StateEstimate& e) {
  return e.forces_valid && e.arms_valid && std::isfinite(e.gripper_force_n[0][2]) &&
         std::isfinite(e.gripper_force_n[1][2]);
}

double force_z_n(const StateEstimate& e) {
  return e.gripper_force_n[0][2] + e.gripper_force_n[1][2];
}

}  // namespace

const char* validate(const ArmLiftConfig& c) {
  if (!std::isfinite(c.gain) || c.gain < 0.0 || c.gain > 1.0)
    return "lift.gain: expected a number in [0, 1]";
  if (!std::isfinite(c.carried_force_n) || c.carried_force_n < 0.0 || c.carried_force_n > 500.0)
    return "lift.carried_force_n: expected a number in [0, 500] N";
  // 0 would hand the whole weight to the person, and no load would ever be seen as lost.
  if (c.enabled && !(c.carried_force_n > 0.0))
    return "lift.carried_force_n: expected > 0 with lift.enabled (the robot's share at rest: the "
           "telemetry's force_z_n while it holds the table still)";
  if (!std::isfinite(c.deflection_band_m) || c.deflection_band_m < 0.0 || c.deflection_band_m > 0.2)
    return "lift.deflection_band_m: expected a number in [0, 0.2] m";
  if (!std::isfinite(c.force_time_s) || c.force_time_s < 0.05 || c.force_time_s > 100.0)
    return "lift.force_time_s: expected a number in [0.05, 100] s";
  if (!std::isfinite(c.max_lift_m) || c.max_lift_m < 0.0 || c.max_lift_m > 0.5)
    return "lift.max_lift_m: expected a number in [0, 0.5] m";
  // k_z needs a spring in every joint: one without would make the vertical stiffness zero.
  for (double k : c.stiffness_nm_per_rad) {
    if (c.enabled && !(std::isfinite(k) && k > 0.0))
      return "stiffness_nm_per_rad: expected every joint > 0 with lift.enabled (the lift's k_z)";
  }
  if (!std::isfinite(c.joint_margin_rad) || c.joint_margin_rad < 0.0 || c.joint_margin_rad > 0.5)
    return "joint_margin_rad: expected a number in [0, 0.5] rad (safety.joint_position_margin_rad)";
  return nullptr;
}

void ArmLift::reset() {
  have_start_ = false;
  engaged_ = false;
  lift_m_ = 0.0;
}

void ArmLift::rest() {
  engaged_ = false;
  light_ticks_ = 0;
  lift_m_ = 0.0;
  hold_q_ = start_q_;
}

void ArmLift::start(const StateEstimate& estimate) {
  start_q_ = estimate.reference_q_rad;
  hold_q_ = start_q_;
  // k_z: the vertical entry of the grippers' positional stiffness (J_v K^-1 J_v^T)^-1, both arms
  // in parallel: the table holds the grippers along x and y (the simulated grasp leaves them free
  // to turn), so that entry, not 1 / the vertical compliance, is what a vertical deflection
  // meets. The simulation's carry pose: 313 N/m (its 9.7 N share sags 2.9 cm, 340 N/m apparent).
  stiffness_z_n_per_m_ = 0.0;
  for (std::size_t a = 0; a < hal::kArms; ++a) {
    const auto arm = static_cast<model::Arm>(a);
    model::Jacobian6x7 jac;
    model::gripper_pose_and_jacobian(arm, model::to_joint_vector(start_q_[a]),
                                     config_.gripper_offset_m, start_pose_[a], jac);
    Eigen::Matrix3d compliance = Eigen::Matrix3d::Zero();
    for (int j = 0; j < model::kArmJoints; ++j) {
      const double k = config_.stiffness_nm_per_rad[static_cast<std::size_t>(j)];
      if (k > 0.0) compliance += jac.block<3, 1>(0, j) * jac.block<3, 1>(0, j).transpose() / k;
    }
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(compliance);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 1e-12)) continue;
    const double k_z = ldlt.solve(Eigen::Vector3d::UnitZ())(2);
    if (std::isfinite(k_z) && k_z > 0.0) stiffness_z_n_per_m_ += k_z;
  }
  lift_m_ = 0.0;
  engaged_ = false;
  have_start_ = true;
}

bool ArmLift::loaded(const StateEstimate& e) const {
  return engaged_ && e.reference_set && e.arms_valid && force_known(e) &&
         std::fabs(force_z_n(e)) >= kLoadLostFraction * config_.carried_force_n;
}

double ArmLift::force_rate_mps(const StateEstimate& e) const {
  if (!config_.enabled || !have_start_ || !loaded(e) || !(stiffness_z_n_per_m_ > 0.0)) return 0.0;
  // Less upward force than carried: the table rose above the hold, so the hold follows it up.
  return (config_.carried_force_n - force_z_n(e)) / (stiffness_z_n_per_m_ * config_.force_time_s);
}

double ArmLift::prediction_rate_mps(const StateEstimate& e, double predicted_vz_mps) const {
  if (!config_.enabled || !have_start_ || !loaded(e) || !std::isfinite(predicted_vz_mps))
    return 0.0;
  return config_.gain * predicted_vz_mps;
}

double ArmLift::force_error_z_n(const StateEstimate& e) const {
  if (!config_.enabled || !force_known(e)) return 0.0;
  return force_z_n(e) - config_.carried_force_n;
}

void ArmLift::update(const StateEstimate& estimate, double rate_mps, double dt_s, bool active) {
  if (!estimate.reference_set) {
    reset();
    return;
  }
  if (!have_start_ || estimate.reference_q_rad != start_q_) start(estimate);
  active = active && config_.enabled;
  if (active && !engaged_ && force_known(estimate) &&
      std::fabs(force_z_n(estimate)) >= kEngageFraction * config_.carried_force_n) {
    engaged_ = true;
    light_ticks_ = 0;
  }
  if (engaged_ && !loaded(estimate) && ++light_ticks_ >= kLostTicks) engaged_ = false;
  if (loaded(estimate)) light_ticks_ = 0;
  if (!active || !std::isfinite(dt_s)) {
    step_reference();
    return;
  }
  const double max_step_m = kMaxRateMps * dt_s;
  const double proposed_m = std::isfinite(rate_mps)
                                ? lift_m_ + std::clamp(rate_mps * dt_s, -max_step_m, max_step_m)
                                : lift_m_;
  if (loaded(estimate) && stiffness_z_n_per_m_ > 0.0) {
    // Above the grippers by the deflection that carries F_carried on the start pose's stiffness,
    // +- the band, whatever the force reads: at 0.2 m of horizontal displacement the effort-based
    // reading erred by 4 N low (open_long seed 6, the hold 3 cm too high) and by tens of N high
    // (hallway_left seed 7, 13 cm too low). The force term may not push the hold further out of
    // the band; the band's edge moves with the grippers, so a hold left outside is brought back
    // at a bounded rate instead of being stepped.
    const double carry_m = config_.carried_force_n / stiffness_z_n_per_m_;
    const double lo_m = estimate.mean_displacement_m[2] + carry_m - config_.deflection_band_m;
    const double hi_m = lo_m + 2.0 * config_.deflection_band_m;
    double next_m = std::clamp(proposed_m, std::min(lo_m, lift_m_), std::max(hi_m, lift_m_));
    const double step_m = kBandRateMps * dt_s;
    if (next_m > hi_m) next_m = std::max(hi_m, next_m - step_m);
    if (next_m < lo_m) next_m = std::min(lo_m, next_m + step_m);
    lift_m_ = next_m;
  } else {
    lift_m_ = proposed_m;
  }
  lift_m_ = std::clamp(lift_m_, -config_.max_lift_m, config_.max_lift_m);
  step_reference();
}

void ArmLift::step_reference() {
  if (lift_m_ == 0.0 && hold_q_ == start_q_) return;  // nothing to track: the start pose, exact

  const model::JointLimits& limits = model::baxter_joint_limits();
  for (std::size_t a = 0; a < hal::kArms; ++a) {
    const auto arm = static_cast<model::Arm>(a);
    const model::ArmPose& start = start_pose_[a];
    const Eigen::Vector3d target = start.position_m + Eigen::Vector3d(0.0, 0.0, lift_m_);
    model::JointVector q = model::to_joint_vector(hold_q_[a]);
    model::ArmPose pose;
    model::Jacobian6x7 jac;
    model::gripper_pose_and_jacobian(arm, q, config_.gripper_offset_m, pose, jac);
    Eigen::Matrix<double, 6, 1> err;
    err.head<3>() = target - pose.position_m;
    // Small-angle orientation error that turns the reference's frame onto the start frame.
    err.tail<3>() = 0.5 * (pose.rotation.col(0).cross(start.rotation.col(0)) +
                           pose.rotation.col(1).cross(start.rotation.col(1)) +
                           pose.rotation.col(2).cross(start.rotation.col(2)));
    const Eigen::Matrix<double, 6, 6> jjt =
        jac * jac.transpose() + kDampingSq * Eigen::Matrix<double, 6, 6>::Identity();
    q += jac.transpose() * jjt.ldlt().solve(err);
    for (int j = 0; j < model::kArmJoints; ++j) {
      const auto ju = static_cast<std::size_t>(j);
      q(j) = std::clamp(q(j), limits.lower_rad[ju] + config_.joint_margin_rad,
                        limits.upper_rad[ju] - config_.joint_margin_rad);
    }
    if (!q.allFinite()) continue;  // keep the last good reference (a NaN must not reach a drive)
    Eigen::Map<model::JointVector>(hold_q_[a].data()) = q;
  }
}

}  // namespace tandem::ctrl
