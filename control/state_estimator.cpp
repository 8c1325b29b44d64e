#include "control/state_estimator.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>

#include "model/baxter_kinematics.hpp"

namespace tandem::ctrl {
namespace {

bool finite_all(const hal::JointArray& a) {
  for (double v : a) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

bool finite_all(const std::array<double, hal::kWheels>& a) {
  for (double v : a) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

bool finite_twist(const model::BaseTwist& t) {
  return std::isfinite(t.vx_mps) && std::isfinite(t.vy_mps) && std::isfinite(t.wz_radps);
}

double wrap_pi(double a) {
  constexpr double kPi = 3.14159265358979323846;
  return std::remainder(a, 2.0 * kPi);
}

double line_yaw(const std::array<Vec3, hal::kArms>& g) {
  // left -> right gripper line, projected on the base plane
  return std::atan2(g[1][1] - g[0][1], g[1][0] - g[0][0]);
}

}  // namespace

const char* validate(const StateEstimatorConfig& c) {
  if (!valid(c.geometry)) return "geometry: expected finite positive wheel radius and half sizes";
  if (!std::isfinite(c.gripper_offset_m) || c.gripper_offset_m < 0.0 || c.gripper_offset_m > 0.5)
    return "gripper_offset_m: expected a number in [0, 0.5] m";
  if (const char* e = validate(c.filter)) return e;
  if (!(c.max_odometry_step_s >= c.filter.sample_period_s) ||
      !std::isfinite(c.max_odometry_step_s))
    return "max_odometry_step_s: expected a finite number >= filter.sample_period_s";
  if (c.max_bridged_gap_periods < 1 || c.max_bridged_gap_periods > kMaxBridgedGapPeriods)
    return "max_bridged_gap_periods: expected an integer in [1, 64]";
  return nullptr;
}

StateEstimator::StateEstimator(const StateEstimatorConfig& config)
    : config_(config), filter_(config.filter) {
  reset();
}

void StateEstimator::reset() {
  est_ = StateEstimate{};
  filter_.reset();
  have_push_ = false;
  last_push_ns_ = 0;
  last_pushed_m_ = {};
  have_base_stamp_ = false;
  last_base_stamp_ns_ = 0;
  last_twist_ = model::BaseTwist{};
  want_reference_ = true;
  have_arms_ = false;
  reference_position_m_ = {};
  reference_line_yaw_rad_ = 0.0;
}

void StateEstimator::capture_reference() { want_reference_ = true; }

void StateEstimator::integrate_odometry(const SensorFrame& frame) {
  est_.odometry_valid = false;
  if (frame.base_status != hal::Status::ok || !finite_all(frame.base.velocity_radps)) return;
  const model::BaseTwist twist =
      model::mecanum_forward(config_.geometry, frame.base.velocity_radps);
  if (!finite_twist(twist)) return;
  est_.base_twist = twist;
  const std::int64_t stamp = frame.base.stamp_ns;
  if (!have_base_stamp_) {
    have_base_stamp_ = true;
    last_base_stamp_ns_ = stamp;
    last_twist_ = twist;
    est_.odometry_valid = true;
    return;
  }
  const double dt = static_cast<double>(stamp - last_base_stamp_ns_) * 1e-9;
  last_base_stamp_ns_ = stamp;
  const model::BaseTwist prev = last_twist_;
  last_twist_ = twist;
  if (dt < 0.0 || dt > config_.max_odometry_step_s) return;
  // Trapezoid in the base frame, rotated at the mid-step heading: second-order accurate, which
  // keeps 200 Hz odometry drift far below the motion-capture noise the predictor was trained on.
  const double vx = 0.5 * (prev.vx_mps + twist.vx_mps);
  const double vy = 0.5 * (prev.vy_mps + twist.vy_mps);
  const double wz = 0.5 * (prev.wz_radps + twist.wz_radps);
  PlanarPose& p = est_.base_pose;
  const double yaw_mid = p.yaw_rad + 0.5 * wz * dt;
  const double c = std::cos(yaw_mid);
  const double s = std::sin(yaw_mid);
  p.x_m += (c * vx - s * vy) * dt;
  p.y_m += (s * vx + c * vy) * dt;
  p.yaw_rad = wrap_pi(p.yaw_rad + wz * dt);
  est_.odometry_valid = true;
}

namespace {

// F = (Jv Jv^T)^-1 Jv tau; false when the torques are not finite or the arm is singular.
bool gripper_force(const model::Jacobian6x7& j, const hal::JointState& js, Vec3& out) {
  out = Vec3{};
  const model::JointVector tau = model::to_joint_vector(js.effort_nm);
  if (!tau.allFinite()) return false;
  const Eigen::Matrix<double, 3, 7> jv = j.topRows<3>();
  const Eigen::Matrix3d a = jv * jv.transpose();
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(a);
  if (ldlt.info() != Eigen::Success || std::abs(a.determinant()) < 1e-9) return false;
  const Eigen::Vector3d f = ldlt.solve(jv * tau);
  if (!f.allFinite()) return false;
  out = {f.x(), f.y(), f.z()};
  return true;
}

}  // namespace

void StateEstimator::update_arms(const SensorFrame& frame) {
  // One chain walk per arm gives both the gripper's pose and its Jacobian (the trigonometry is
  // most of the tick's arithmetic where floating point is slow, as under QEMU in the HIL).
  std::array<Vec3, hal::kArms> g{};
  est_.forces_valid = true;
  est_.arms_valid = true;
  for (int a = 0; a < hal::kArms; ++a) {
    const auto i = static_cast<std::size_t>(a);
    bool ok = frame.arm_status[i] == hal::Status::ok && finite_all(frame.arm[i].position_rad);
    if (ok) {
      model::ArmPose pose;
      model::Jacobian6x7 jac;
      model::gripper_pose_and_jacobian(static_cast<model::Arm>(a),
                                       model::to_joint_vector(frame.arm[i].position_rad),
                                       config_.gripper_offset_m, pose, jac);
      g[i] = {pose.position_m.x(), pose.position_m.y(), pose.position_m.z()};
      ok = gripper_force(jac, frame.arm[i], est_.gripper_force_n[i]);
    } else {
      est_.arms_valid = false;
    }
    if (!ok) {
      est_.gripper_force_n[i] = Vec3{};
      est_.forces_valid = false;
    }
  }
  // A half-valid pair is not used: the handle is the mid-point of both grippers.
  if (!est_.arms_valid) return;
  est_.gripper_position_m = g;
  have_arms_ = true;
  if (want_reference_) {
    want_reference_ = false;
    reference_position_m_ = g;
    reference_line_yaw_rad_ = line_yaw(g);
    for (int a = 0; a < hal::kArms; ++a) {
      const auto i = static_cast<std::size_t>(a);
      est_.reference_q_rad[i] = frame.arm[i].position_rad;
    }
    est_.reference_set = true;
  }
  Vec3 mean{};
  for (std::size_t i = 0; i < hal::kArms; ++i) {
    for (std::size_t k = 0; k < 3; ++k) {
      est_.gripper_displacement_m[i][k] = g[i][k] - reference_position_m_[i][k];
      mean[k] += 0.5 * est_.gripper_displacement_m[i][k];
    }
  }
  est_.mean_displacement_m = mean;
  est_.yaw_displacement_rad = wrap_pi(line_yaw(g) - reference_line_yaw_rad_);
}

void StateEstimator::push_filter(std::int64_t now_ns) {
  const Vec3& p = est_.table_position_m;
  const double period_ns = config_.filter.sample_period_s * 1e9;
  const long long k =
      have_push_ ? std::llround(static_cast<double>(now_ns - last_push_ns_) / period_ns) : 1;
  if (k > config_.max_bridged_gap_periods || k < 0) {
    filter_.reset();  // history lost (or time went backwards): start again from here
    est_.history_reset = true;
  }
  // k == 0 (a tick early): a repeat of the same instant; still one sample, as before.
  const int n = k > 1 && k <= config_.max_bridged_gap_periods ? static_cast<int>(k) : 1;
  for (int j = 1; j <= n; ++j) {
    Vec3 x = p;
    if (j < n) {
      const double f = static_cast<double>(j) / n;
      for (std::size_t i = 0; i < 3; ++i) x[i] = last_pushed_m_[i] + f * (p[i] - last_pushed_m_[i]);
    }
    filter_.push(x);
    est_.samples[static_cast<std::size_t>(j - 1)] = filter_.sample();
  }
  est_.new_samples = n;
  have_push_ = true;
  last_push_ns_ = now_ns;
  last_pushed_m_ = p;
  est_.filter_ready = filter_.ready();
  est_.sample = filter_.sample();
}

const StateEstimate& StateEstimator::update(const SensorFrame& frame) {
  ++est_.updates;
  est_.new_samples = 0;
  est_.history_reset = false;
  integrate_odometry(frame);
  update_arms(frame);

  // The handle in the world: base pose composed with the grippers' mid-point (base frame).
  // Nothing is pushed before both sources have been seen once, so the filter never starts
  // from a made-up position.
  if (have_arms_ && have_base_stamp_) {
    const auto& g = est_.gripper_position_m;
    const double mx = 0.5 * (g[0][0] + g[1][0]);
    const double my = 0.5 * (g[0][1] + g[1][1]);
    const double mz = 0.5 * (g[0][2] + g[1][2]);
    const PlanarPose& p = est_.base_pose;
    const double c = std::cos(p.yaw_rad);
    const double s = std::sin(p.yaw_rad);
    est_.table_position_m = {p.x_m + c * mx - s * my, p.y_m + s * mx + c * my, mz};
    push_filter(frame.now_ns);
  }
  bool finite = true;
  for (float v : est_.sample) finite = finite && std::isfinite(v);
  est_.valid = est_.arms_valid && est_.odometry_valid && est_.reference_set &&
               est_.filter_ready && finite;
  return est_;
}

}  // namespace tandem::ctrl
