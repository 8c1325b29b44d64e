#include "hal/sim/sim_world.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace tandem::sim {
namespace {

// Right arm, found offline by damped least-squares IK for the pose documented in the header
// (gripper at (0.75, -0.25, -0.05) in the URDF base frame, hand z down, hand x backward) with
// a null-space pull toward mid-range; tests/sim/test_world.cpp checks the pose.
constexpr std::array<double, model::kArmJoints> kNominalRight{
    0.730791510, -0.397686072, 0.114064655, 1.197479480, -0.149915767, 0.778964158, 0.096810198};

Eigen::Matrix3d rot_z(double yaw) {
  return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

bool positive(double v) { return std::isfinite(v) && v > 0.0; }
bool non_negative(double v) { return std::isfinite(v) && v >= 0.0; }

// Velocity of a point fixed in a body that yaws at `yaw_rate` with offset r (world frame).
Eigen::Vector3d yaw_cross(double yaw_rate, const Eigen::Vector3d& r) {
  return Eigen::Vector3d(-yaw_rate * r.y(), yaw_rate * r.x(), 0.0);
}

}  // namespace

model::JointVector nominal_arm_configuration(model::Arm arm) {
  model::JointVector q = model::to_joint_vector(kNominalRight);
  if (arm == model::Arm::left) {
    for (int j : {0, 2, 4, 6}) q(j) = -q(j);
  }
  return q;
}

const char* validate(const WorldConfig& c) {
  const TableConfig& t = c.table;
  if (!positive(t.mass_kg)) return "world.table.mass_kg: expected a finite value > 0";
  if (!positive(t.length_m)) return "world.table.length_m: expected a finite value > 0";
  if (!positive(t.width_m)) return "world.table.width_m: expected a finite value > 0";
  if (!non_negative(t.grasp_inset_m) || t.grasp_inset_m >= 0.5 * t.length_m) {
    return "world.table.grasp_inset_m: expected 0 <= value < length_m / 2";
  }
  if (!positive(t.grasp_stiffness_n_per_m)) return "world.table.grasp_stiffness_n_per_m: expected > 0";
  if (!non_negative(t.grasp_damping_ns_per_m)) return "world.table.grasp_damping_ns_per_m: expected >= 0";
  if (!non_negative(t.gravity_mps2)) return "world.table.gravity_mps2: expected >= 0";
  const HumanConfig& h = c.human;
  if (!non_negative(h.stiffness_n_per_m)) return "world.human.stiffness_n_per_m: expected >= 0";
  if (!non_negative(h.damping_ns_per_m)) return "world.human.damping_ns_per_m: expected >= 0";
  if (!non_negative(h.yaw_stiffness_nm_per_rad)) return "world.human.yaw_stiffness_nm_per_rad: expected >= 0";
  if (!non_negative(h.yaw_damping_nms_per_rad)) return "world.human.yaw_damping_nms_per_rad: expected >= 0";
  if (!(non_negative(h.weight_share) && h.weight_share <= 1.0)) return "world.human.weight_share: expected 0..1";
  if (!positive(h.max_force_n)) return "world.human.max_force_n: expected > 0";
  if (!non_negative(h.hold_inset_m) || h.hold_inset_m >= 0.5 * t.length_m) {
    return "world.human.hold_inset_m: expected 0 <= value < table.length_m / 2";
  }
  if (!std::isfinite(c.geometry.arm_base_height_m)) return "world.geometry.arm_base_height_m: expected a finite value";
  if (!non_negative(c.geometry.gripper_offset_m)) return "world.geometry.gripper_offset_m: expected >= 0";
  if (!model::valid(c.geometry.base))
    return "world.geometry.base: expected wheel radius, half length, half width > 0";
  if (!non_negative(c.settle_s)) return "world.settle_s: expected >= 0";
  if (!positive(c.settle_step_s)) return "world.settle_step_s: expected > 0";
  return nullptr;
}

SimWorld::SimWorld(const WorldConfig& config, ArmPlant& arms,
                   const std::array<const canopen::DriveEmulator*, model::kMecanumWheels>& wheels,
                   LeaderPath path, std::int64_t start_ns, std::int64_t plan_delay_ns,
                   Settle settle)
    : config_(config),
      arms_(arms),
      wheels_(wheels),
      path_(std::move(path)),
      start_ns_(start_ns + plan_delay_ns),
      now_ns_(start_ns),
      plan_delay_ns_(plan_delay_ns),
      plant_(&arms) {
  const std::array<double, 4>& start = plan().start;
  const TableConfig& t = config_.table;
  yaw_inertia_kgm2_ = t.mass_kg * (t.length_m * t.length_m + t.width_m * t.width_m) / 12.0;
  hold_local_m_ = Eigen::Vector3d(0.5 * t.length_m - config_.human.hold_inset_m, 0.0, 0.0);

  // Where the grippers are now, in the frame of the base centre (URDF base lifted).
  std::array<Eigen::Vector3d, hal::kArms> grip_b;
  for (int a = 0; a < hal::kArms; ++a) {
    grip_b[idx(a)] = model::gripper_pose(static_cast<model::Arm>(a), arms_.position_rad(a),
                                         config_.geometry.gripper_offset_m)
                         .position_m +
                     Eigen::Vector3d(0.0, 0.0, config_.geometry.arm_base_height_m);
  }
  const Eigen::Vector3d mid = 0.5 * (grip_b[0] + grip_b[1]);
  const Eigen::Vector3d centre_b = mid + Eigen::Vector3d(0.5 * t.length_m - t.grasp_inset_m, 0, 0);
  for (int a = 0; a < hal::kArms; ++a) grasp_local_m_[idx(a)] = grip_b[idx(a)] - centre_b;

  // Place the base so the table centre starts at the plan's start.
  base_.yaw_rad = start[3];
  const Eigen::Vector3d c_w = rot_z(base_.yaw_rad) * centre_b;
  base_.x_m = start[0] - c_w.x();
  base_.y_m = start[1] - c_w.y();
  table_.position_m = Eigen::Vector3d(start[0], start[1], centre_b.z());
  table_.yaw_rad = start[3];
  intent_offset_ = {0.0, 0.0, centre_b.z() - start[2], 0.0};
  human_ff_force_n_ = Eigen::Vector3d(0.0, 0.0, config_.human.weight_share * t.mass_kg * t.gravity_mps2);
  for (auto& v : grip_pos_) v.setZero();
  for (auto& v : grip_force_) v.setZero();

  if (settle == Settle::now) {
    settle_some(std::numeric_limits<int>::max());
  } else {
    held_.hold(arms_);
    plant_ = &held_;
  }
}

void SimWorld::HeldArms::hold(const ArmPlant& arms) {
  for (int a = 0; a < hal::kArms; ++a) {
    q_[idx(a)] = arms.position_rad(a);
    qd_[idx(a)] = arms.velocity_radps(a);
    tau_[idx(a)].setZero();
  }
}

void SimWorld::HeldArms::step(double /*dt_s*/,
                              const std::array<model::JointVector, hal::kArms>& tau_nm) {
  tau_ = tau_nm;
}

bool SimWorld::settle_some(int max_steps) {
  if (settled_) return true;
  // Time frozen at the start: wheels are not read (the base stands still).
  const int n = static_cast<int>(std::lround(config_.settle_s / config_.settle_step_s));
  const auto saved = wheels_;
  wheels_.fill(nullptr);
  for (int i = 0; i < max_steps && settle_steps_done_ < n; ++i, ++settle_steps_done_) {
    step(config_.settle_step_s);
  }
  wheels_ = saved;
  if (settle_steps_done_ < n) return false;
  // Re-anchor the human on the settled table: what they pushed with at the end of settling
  // becomes a constant feed-forward (holding their share of the weight against the arms'
  // compliance), and the intent is shifted so it starts exactly at the table. Equilibrium is
  // kept and the intent and the table coincide at t = 0.
  human_ff_force_n_ = human_force_;
  human_ff_torque_nm_ = human_torque_;
  const TablePose in0 = leader(0.0);
  intent_offset_ = {table_.position_m.x() - in0.x_m, table_.position_m.y() - in0.y_m,
                    table_.position_m.z() - in0.z_m, table_.yaw_rad - in0.yaw_rad};
  table_.acceleration_mps2.setZero();
  table_.yaw_acc_radps2 = 0.0;
  steps_ = 0;
  settled_ = true;
  if (plant_ == &held_) {
    plant_ = &arms_;
    arms_.step(0.0, held_.torque_nm());
  }
  return true;
}

void SimWorld::restart_clock(std::int64_t now_ns) {
  now_ns_ = now_ns;
  start_ns_ = now_ns + plan_delay_ns_;
}

double SimWorld::elapsed_s() const { return 1e-9 * static_cast<double>(now_ns_ - start_ns_); }

const TrialPlan& SimWorld::plan() const {
  if (const auto* r = std::get_if<RecordedLeader>(&path_)) return r->plan();
  return std::get<TrialPlan>(path_);
}

TablePose SimWorld::leader(double t_s) const {
  t_s = std::max(t_s, 0.0);  // the plan's delay: the start, held
  if (const auto* r = std::get_if<RecordedLeader>(&path_)) return r->at(t_s);
  return leader_at(std::get<TrialPlan>(path_), t_s);
}

TablePose SimWorld::human_intent_at(double t_s) const {
  TablePose p = leader(t_s);
  p.x_m += intent_offset_[0];
  p.y_m += intent_offset_[1];
  p.z_m += intent_offset_[2];
  p.yaw_rad += intent_offset_[3];
  return p;
}

Eigen::Matrix3d SimWorld::base_rotation() const { return rot_z(base_.yaw_rad); }

double SimWorld::goal_error_m() const {
  const TablePose goal = human_intent_at(plan().duration_s);
  return std::hypot(table_.position_m.x() - goal.x_m, table_.position_m.y() - goal.y_m);
}

double SimWorld::goal_yaw_error_rad() const {
  constexpr double kTwoPi = 6.28318530717958647692;
  const TablePose goal = human_intent_at(plan().duration_s);
  return std::fabs(std::remainder(table_.yaw_rad - goal.yaw_rad, kTwoPi));
}

SimWorld::InBase SimWorld::intent_in_base_frame() const {
  const TablePose intent = human_intent();
  const double c = std::cos(base_.yaw_rad);
  const double s = std::sin(base_.yaw_rad);
  const double dx = table_.position_m.x() - base_.x_m;
  const double dy = table_.position_m.y() - base_.y_m;
  InBase r;
  r.x_m = c * dx + s * dy;
  r.y_m = -s * dx + c * dy;
  r.vx_mps = c * intent.vx_mps + s * intent.vy_mps;
  r.vy_mps = -s * intent.vx_mps + c * intent.vy_mps;
  return r;
}

// The last step's force with the velocity that step produced: the integrator moves the table by
// that velocity (semi-implicit Euler), so their product is the power the step really delivered.
double SimWorld::human_power_w() const {
  const Eigen::Vector3d r_hold = rot_z(table_.yaw_rad) * hold_local_m_;
  const Eigen::Vector3d v_hold = table_.velocity_mps + yaw_cross(table_.yaw_rate_radps, r_hold);
  return human_force_.dot(v_hold) + human_torque_ * table_.yaw_rate_radps;
}

Eigen::Vector3d SimWorld::base_point_velocity_mps(const Eigen::Vector3d& point_m) const {
  const Eigen::Vector3d r(point_m.x() - base_.x_m, point_m.y() - base_.y_m, 0.0);
  return base_rotation() * Eigen::Vector3d(twist_.vx_mps, twist_.vy_mps, 0.0) +
         yaw_cross(twist_.wz_radps, r);
}

void SimWorld::set_external_force(const Eigen::Vector3d& force_n, std::int64_t until_ns) {
  external_force_ = force_n;
  external_until_ns_ = until_ns;
}

void SimWorld::advance_to(std::int64_t now_ns) {
  if (now_ns <= now_ns_) return;
  const double dt = 1e-9 * static_cast<double>(now_ns - now_ns_);
  now_ns_ = now_ns;  // forces that depend on time (intent, pushes) use the step's end time
  step(dt);
}

void SimWorld::step(double dt) {
  const TableConfig& tc = config_.table;
  const WorldGeometry& g = config_.geometry;

  // Base twist from the drives' actual wheel speeds.
  model::WheelSpeeds w{};
  for (std::size_t i = 0; i < w.size(); ++i) {
    w[i] = wheels_[i] != nullptr ? wheels_[i]->actual_velocity_radps() : 0.0;
  }
  twist_ = model::mecanum_forward(g.base, w);
  const Eigen::Matrix3d rb = base_rotation();
  const Eigen::Vector3d pb(base_.x_m, base_.y_m, 0.0);
  const Eigen::Vector3d vb = rb * Eigen::Vector3d(twist_.vx_mps, twist_.vy_mps, 0.0);

  // Table points.
  const Eigen::Matrix3d rt = rot_z(table_.yaw_rad);
  Eigen::Vector3d force_sum(0.0, 0.0, -tc.mass_kg * tc.gravity_mps2);
  double torque_sum = 0.0;
  std::array<model::JointVector, hal::kArms> tau_ext;
  for (int a = 0; a < hal::kArms; ++a) {
    const auto k = idx(a);
    model::ArmPose pose;
    model::Jacobian6x7 jac;
    model::gripper_pose_and_jacobian(static_cast<model::Arm>(a), plant_->position_rad(a),
                                     g.gripper_offset_m, pose, jac);
    const Eigen::Vector3d r_w = rb * (pose.position_m + Eigen::Vector3d(0.0, 0.0, g.arm_base_height_m));
    const Eigen::Vector3d p_grip = pb + r_w;
    const Eigen::Vector3d v_grip =
        vb + yaw_cross(twist_.wz_radps, r_w) + rb * (jac.topRows<3>() * plant_->velocity_radps(a));
    const Eigen::Vector3d r_t = rt * grasp_local_m_[k];
    const Eigen::Vector3d p_grasp = table_.position_m + r_t;
    const Eigen::Vector3d v_grasp = table_.velocity_mps + yaw_cross(table_.yaw_rate_radps, r_t);
    const Eigen::Vector3d stretch = p_grip - p_grasp;
    const Eigen::Vector3d f_table =
        tc.grasp_stiffness_n_per_m * stretch + tc.grasp_damping_ns_per_m * (v_grip - v_grasp);
    force_sum += f_table;
    torque_sum += r_t.x() * f_table.y() - r_t.y() * f_table.x();
    grip_pos_[k] = p_grip;
    grip_force_[k] = -f_table;
    stretch_[k] = stretch.norm();
    // The gripper feels -f_table; in the URDF base frame, through J^T.
    tau_ext[k] = jac.topRows<3>().transpose() * (rb.transpose() * grip_force_[k]);
  }

  // The human's far-end hold, pulled toward where the intent puts it.
  human_force_.setZero();
  human_torque_ = 0.0;
  if (human_engaged_) {
    const HumanConfig& hc = config_.human;
    const TablePose in = human_intent_at(elapsed_s());
    const Eigen::Vector3d r_target = rot_z(in.yaw_rad) * hold_local_m_;
    const Eigen::Vector3d p_target = Eigen::Vector3d(in.x_m, in.y_m, in.z_m) + r_target;
    const Eigen::Vector3d v_target =
        Eigen::Vector3d(in.vx_mps, in.vy_mps, in.vz_mps) + yaw_cross(in.yaw_rate_rps, r_target);
    const Eigen::Vector3d r_hold = rt * hold_local_m_;
    const Eigen::Vector3d p_hold = table_.position_m + r_hold;
    const Eigen::Vector3d v_hold = table_.velocity_mps + yaw_cross(table_.yaw_rate_radps, r_hold);
    Eigen::Vector3d pull = hc.stiffness_n_per_m * (p_target - p_hold) +
                           hc.damping_ns_per_m * (v_target - v_hold);
    const double pull_n = pull.norm();
    if (pull_n > hc.max_force_n) pull *= hc.max_force_n / pull_n;
    human_force_ = pull + human_ff_force_n_;
    human_torque_ = hc.yaw_stiffness_nm_per_rad * (in.yaw_rad - table_.yaw_rad) +
                    hc.yaw_damping_nms_per_rad * (in.yaw_rate_rps - table_.yaw_rate_radps) +
                    human_ff_torque_nm_;
    force_sum += human_force_;
    torque_sum += r_hold.x() * human_force_.y() - r_hold.y() * human_force_.x() + human_torque_;
  }
  if (now_ns_ < external_until_ns_) force_sum += external_force_;

  // Semi-implicit Euler for the table.
  table_.acceleration_mps2 = force_sum / tc.mass_kg;
  table_.yaw_acc_radps2 = torque_sum / yaw_inertia_kgm2_;
  table_.velocity_mps += table_.acceleration_mps2 * dt;
  table_.yaw_rate_radps += table_.yaw_acc_radps2 * dt;
  table_.position_m += table_.velocity_mps * dt;
  table_.yaw_rad += table_.yaw_rate_radps * dt;

  plant_->step(dt, tau_ext);

  // Base pose: the twist is constant over the step; midpoint heading.
  const double yaw_mid = base_.yaw_rad + 0.5 * twist_.wz_radps * dt;
  const double c = std::cos(yaw_mid), s = std::sin(yaw_mid);
  base_.x_m += (c * twist_.vx_mps - s * twist_.vy_mps) * dt;
  base_.y_m += (s * twist_.vx_mps + c * twist_.vy_mps) * dt;
  base_.yaw_rad += twist_.wz_radps * dt;
  ++steps_;
}

void SimWorld::hash_into(StateHash& h) const {
  h.add(now_ns_);
  h.add(steps_);
  h.add(base_.x_m);
  h.add(base_.y_m);
  h.add(base_.yaw_rad);
  for (int i = 0; i < 3; ++i) {
    h.add(table_.position_m(i));
    h.add(table_.velocity_mps(i));
    h.add(human_force_(i));
  }
  h.add(table_.yaw_rad);
  h.add(table_.yaw_rate_radps);
  h.add(human_engaged_);
}

}  // namespace tandem::sim
