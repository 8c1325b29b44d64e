#include "control/safety_monitor.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace tandem::ctrl {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool finite_pos(double v) {
  return std::isfinite(v) && v > 0.0;
}

bool finite_all(const hal::JointArray& a) {
  for (double v : a) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

bool is_drive_fault(hal::DriveState s) {
  return s == hal::DriveState::fault || s == hal::DriveState::fault_reaction_active;
}

double age_s(std::int64_t now_ns, std::int64_t stamp_ns) {
  return static_cast<double>(now_ns - stamp_ns) * 1e-9;
}

}  // namespace

const char* to_string(SafetyState state) {
  switch (state) {
    case SafetyState::init:
      return "init";
    case SafetyState::ready:
      return "ready";
    case SafetyState::running:
      return "running";
    case SafetyState::safe_stop:
      return "safe_stop";
    case SafetyState::fault:
      return "fault";
  }
  return "unknown";
}

const char* validate(const SafetyConfig& c) {
  if (!finite_pos(c.period_s)) return "period_s: expected a finite number > 0";
  if (!(c.joint_position_margin_rad >= 0.0) || !std::isfinite(c.joint_position_margin_rad))
    return "joint_position_margin_rad: expected a finite number >= 0";
  for (std::size_t j = 0; j < hal::kJointsPerArm; ++j) {
    const double lo = c.joint_lower_rad[j] + c.joint_position_margin_rad;
    const double hi = c.joint_upper_rad[j] - c.joint_position_margin_rad;
    if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi))
      return "joint_lower_rad/joint_upper_rad: expected lower + margin < upper - margin per joint";
    if (!finite_pos(c.joint_max_velocity_radps[j]))
      return "joint_max_velocity_radps: expected 7 finite numbers > 0";
    if (!finite_pos(c.max_effort_nm[j])) return "max_effort_nm: expected 7 finite numbers > 0";
    if (!(c.hold_stiffness_nm_per_rad[j] >= 0.0) ||
        !(c.hold_stiffness_nm_per_rad[j] <= c.max_stiffness_nm_per_rad))
      return "hold_stiffness_nm_per_rad: expected 7 numbers in [0, max_stiffness_nm_per_rad]";
    if (!(c.hold_damping_nms_per_rad[j] >= 0.0) ||
        !(c.hold_damping_nms_per_rad[j] <= c.max_damping_nms_per_rad))
      return "hold_damping_nms_per_rad: expected 7 numbers in [0, max_damping_nms_per_rad]";
  }
  if (!finite_pos(c.max_gripper_displacement_m))
    return "max_gripper_displacement_m: expected a finite number > 0";
  if (!(std::isfinite(c.max_grip_span_change_m) && c.max_grip_span_change_m >= 0.0))
    return "max_grip_span_change_m: expected a finite number >= 0 (0 = no check)";
  if (!finite_pos(c.max_stiffness_nm_per_rad))
    return "max_stiffness_nm_per_rad: expected a finite number > 0";
  if (!finite_pos(c.max_damping_nms_per_rad))
    return "max_damping_nms_per_rad: expected a finite number > 0";
  if (!finite_pos(c.max_base_speed_mps)) return "max_base_speed_mps: expected a finite number > 0";
  if (!finite_pos(c.max_base_yaw_rate_radps))
    return "max_base_yaw_rate_radps: expected a finite number > 0";
  if (!finite_pos(c.max_base_accel_mps2))
    return "max_base_accel_mps2: expected a finite number > 0";
  if (c.accel_window_ticks < 1 || c.accel_window_ticks > kMaxAccelWindowTicks)
    return "accel_window_ticks: expected an integer in [1, 63]";
  if (!finite_pos(c.max_wheel_speed_radps))
    return "max_wheel_speed_radps: expected a finite number > 0";
  if (c.max_joint_age_ns <= 0) return "max_joint_age_ns: expected an integer > 0";
  if (c.max_base_age_ns <= 0) return "max_base_age_ns: expected an integer > 0";
  if (c.max_tpdo_age_ns <= 0) return "max_tpdo_age_ns: expected an integer > 0";
  if (c.drive_enable_grace_ticks < 0) return "drive_enable_grace_ticks: expected an integer >= 0";
  if (!finite_pos(c.max_table_speed_mps))
    return "max_table_speed_mps: expected a finite number > 0";
  if (!finite_pos(c.max_table_accel_mps2))
    return "max_table_accel_mps2: expected a finite number > 0";
  if (c.max_prediction_invalid_ticks < 0)
    return "max_prediction_invalid_ticks: expected an integer >= 0";
  if (c.max_consecutive_overruns < 0) return "max_consecutive_overruns: expected an integer >= 0";
  if (c.max_consecutive_write_failures < 0)
    return "max_consecutive_write_failures: expected an integer >= 0";
  if (!finite_pos(c.safe_stop_ramp_s)) return "safe_stop_ramp_s: expected a finite number > 0";
  return nullptr;
}

SafetyMonitor::SafetyMonitor(const SafetyConfig& config)
    : config_(config),
      ramp_ns_(std::llround(config.safe_stop_ramp_s * 1e9)),
      period_ns_(std::llround(config.period_s * 1e9)) {
  out_.wheels.request = hal::DriveRequest::disable;
}

bool SafetyMonitor::has_fault(const char* name) const {
  for (int i = 0; i < fault_count_; ++i) {
    if (std::strcmp(faults_[static_cast<std::size_t>(i)].name, name) == 0) return true;
  }
  return false;
}

void SafetyMonitor::latch(const char* name, std::uint64_t tick, int index, double value) {
  for (int i = 0; i < fault_count_; ++i) {
    const FaultRecord& r = faults_[static_cast<std::size_t>(i)];
    if (r.index == index && std::strcmp(r.name, name) == 0) return;  // already latched
  }
  if (fault_count_ >= kMaxFaults) {
    ++faults_dropped_;
    return;
  }
  faults_[static_cast<std::size_t>(fault_count_++)] = FaultRecord{name, tick, index, value};
  ++new_faults_;
}

void SafetyMonitor::raise(const char* name, std::uint64_t tick, int index, double value) {
  latch(name, tick, index, value);
}

void SafetyMonitor::availability(const char* name, std::uint64_t tick, int index, double value,
                                 bool& available) {
  if (state_ == SafetyState::init || state_ == SafetyState::ready) {
    available = false;
  } else {
    latch(name, tick, index, value);
  }
}

void SafetyMonitor::check_arms(const SensorFrame& frame, const StateEstimate& estimate,
                               double hold_lift_m, const SafetyTick& tick, bool& available) {
  const SafetyConfig& c = config_;
  for (int a = 0; a < hal::kArms; ++a) {
    const auto ai = static_cast<std::size_t>(a);
    const hal::Status st = frame.arm_status[ai];
    const hal::JointState& js = frame.arm[ai];
    if (st == hal::Status::failed || st == hal::Status::invalid_arg) {
      availability(fault::kArmRead, tick.tick, a * hal::kJointsPerArm, kNaN, available);
      continue;  // nothing in the record can be trusted
    }
    if (st == hal::Status::stale) {
      availability(fault::kJointStale, tick.tick, a * hal::kJointsPerArm,
                   age_s(frame.now_ns, js.stamp_ns), available);
    } else if (frame.now_ns - js.stamp_ns > c.max_joint_age_ns) {
      availability(fault::kJointStale, tick.tick, a * hal::kJointsPerArm,
                   age_s(frame.now_ns, js.stamp_ns), available);
    }
    for (int j = 0; j < hal::kJointsPerArm; ++j) {
      const auto ji = static_cast<std::size_t>(j);
      const int index = a * hal::kJointsPerArm + j;
      const double q = js.position_rad[ji];
      const double qd = js.velocity_radps[ji];
      const double tau = js.effort_nm[ji];
      if (!std::isfinite(q) || !std::isfinite(qd) || !std::isfinite(tau)) {
        latch(fault::kNonFiniteInput, tick.tick, index, kNaN);
        continue;
      }
      if (q < c.joint_lower_rad[ji] + c.joint_position_margin_rad ||
          q > c.joint_upper_rad[ji] - c.joint_position_margin_rad) {
        latch(fault::kJointPosition, tick.tick, index, q);
      }
      if (std::fabs(qd) > c.joint_max_velocity_radps[ji]) {
        latch(fault::kJointVelocity, tick.tick, index, qd);
      }
      if (std::fabs(tau) > c.max_effort_nm[ji]) latch(fault::kArmEffort, tick.tick, index, tau);
    }
    if (js.drives_reported) check_joint_drives(js, a, tick, available);
    if (finite_all(js.position_rad)) {
      last_good_q_[ai] = js.position_rad;
      have_good_q_[ai] = true;
    }
    if (estimate.reference_set && estimate.arms_valid) {
      const Vec3& d = estimate.gripper_displacement_m[ai];
      // From the lifted hold while running (0.5 m at most); else the arms hold the measured pose.
      const double dz =
          d[2] - (state_ == SafetyState::running ? std::clamp(hold_lift_m, -0.5, 0.5) : 0.0);
      const double n = std::sqrt(d[0] * d[0] + d[1] * d[1] + dz * dz);
      if (!(n <= c.max_gripper_displacement_m)) {
        latch(fault::kGripperDisplacement, tick.tick, a, n);
      }
    }
  }
  if (estimate.reference_set && estimate.arms_valid) {
    const auto& p = estimate.gripper_position_m;  // start = current - displacement: no state
    const auto& d = estimate.gripper_displacement_m;
    double now2 = 0, start2 = 0;
    for (std::size_t k = 0; k < 3; ++k) {
      const double r = p[0][k] - p[1][k];
      const double r0 = r - (d[0][k] - d[1][k]);
      now2 += r * r;
      start2 += r0 * r0;
    }
    const double change = std::fabs(std::sqrt(now2) - std::sqrt(start2));
    if (change > max_grip_span_change_seen_m_) max_grip_span_change_seen_m_ = change;
    if (c.max_grip_span_change_m > 0.0 && !(change <= c.max_grip_span_change_m))
      latch(fault::kGripSpan, tick.tick, -1, change);
  }
}

// A wheel's or joint's own fault, EMCY or lost heartbeat; true when in a fault state. In init a
// fault or EMCY only blocks: the fault_reset after an operator reset() goes out from there.
bool SafetyMonitor::check_drive_status(const hal::DriveStatus& d, int index, const SafetyTick& tick,
                                       bool& available) {
  const bool faulted = is_drive_fault(d.state);
  if (faulted) {
    if (state_ == SafetyState::init) {
      available = false;
    } else {
      latch(fault::kDriveFault, tick.tick, index, d.statusword);
    }
  }
  if (d.emcy_pending) {
    if (state_ == SafetyState::init) {
      available = false;
    } else {
      latch(fault::kDriveEmcy, tick.tick, index, d.emcy_code);
    }
  }
  if (!d.heartbeat_ok) availability(fault::kDriveHeartbeat, tick.tick, index, 0.0, available);
  return faulted;
}

// Joint drives (on CAN). No drop-out check: the arm HAL reports that as stale or failed.
void SafetyMonitor::check_joint_drives(const hal::JointState& js, int arm, const SafetyTick& tick,
                                       bool& available) {
  for (int j = 0; j < hal::kJointsPerArm; ++j) {
    check_drive_status(js.drive[static_cast<std::size_t>(j)], arm * hal::kJointsPerArm + j, tick,
                       available);
  }
}

void SafetyMonitor::check_base(const SensorFrame& frame, const StateEstimate& estimate,
                               const SafetyTick& tick, bool& available) {
  const SafetyConfig& c = config_;
  const hal::Status st = frame.base_status;
  const hal::WheelBaseState& b = frame.base;
  if (st == hal::Status::failed || st == hal::Status::invalid_arg) {
    availability(fault::kBaseRead, tick.tick, -1, kNaN, available);
  } else {
    if (st == hal::Status::stale || frame.now_ns - b.stamp_ns > c.max_base_age_ns) {
      availability(fault::kBaseStale, tick.tick, -1, age_s(frame.now_ns, b.stamp_ns), available);
    }
    for (int w = 0; w < hal::kWheels; ++w) {
      const auto wi = static_cast<std::size_t>(w);
      if (!std::isfinite(b.velocity_radps[wi]) || !std::isfinite(b.position_rad[wi])) {
        latch(fault::kNonFiniteInput, tick.tick, kWheelIndexBase + w, kNaN);
      }
    }
  }

  // Measured base motion (odometry). The acceleration is a finite difference over a window so a
  // single noisy encoder sample cannot trip it.
  if (!estimate.odometry_valid) {
    ring_count_ = 0;
    return;
  }
  const model::BaseTwist& t = estimate.base_twist;
  const double speed = std::hypot(t.vx_mps, t.vy_mps);
  if (!(speed <= c.max_base_speed_mps)) latch(fault::kBaseSpeed, tick.tick, 0, speed);
  if (!(std::fabs(t.wz_radps) <= c.max_base_yaw_rate_radps)) {
    latch(fault::kBaseSpeed, tick.tick, 2, t.wz_radps);
  }
  // World-frame velocities, so a turn at constant speed shows its centripetal acceleration.
  const double cy = std::cos(estimate.base_pose.yaw_rad);
  const double sy = std::sin(estimate.base_pose.yaw_rad);
  const double wx = cy * t.vx_mps - sy * t.vy_mps;
  const double wy = sy * t.vx_mps + cy * t.vy_mps;
  ring_head_ = (ring_head_ + 1) % kSpeedRing;
  speed_x_ring_[static_cast<std::size_t>(ring_head_)] = wx;
  time_ring_[static_cast<std::size_t>(ring_head_)] = frame.now_ns;
  speed_y_ring_[static_cast<std::size_t>(ring_head_)] = wy;
  if (ring_count_ < kSpeedRing) ++ring_count_;
  const int n = c.accel_window_ticks;
  if (ring_count_ > n) {
    const auto old = static_cast<std::size_t>((ring_head_ - n + kSpeedRing) % kSpeedRing);
    // Over the measured time of the window: late ticks are not a faster change of speed.
    const double dt = static_cast<double>(frame.now_ns - time_ring_[old]) * 1e-9;
    const double span = dt > 0.0 ? dt : n * c.period_s;
    const double acc = std::hypot(wx - speed_x_ring_[old], wy - speed_y_ring_[old]) / span;
    if (!(acc <= c.max_base_accel_mps2)) latch(fault::kBaseAccel, tick.tick, -1, acc);
  }
}

void SafetyMonitor::check_drives(const SensorFrame& frame, const SafetyTick& tick,
                                 bool& available) {
  drive_fault_seen_ = false;
  bool all_enabled = true;
  const int before = fault_count_;
  for (int w = 0; w < hal::kWheels; ++w) {
    const auto wi = static_cast<std::size_t>(w);
    const hal::DriveStatus& d = frame.base.drive[wi];
    const int index = kWheelIndexBase + w;
    if (check_drive_status(d, index, tick, available)) drive_fault_seen_ = true;
    if (frame.now_ns - d.last_tpdo_ns > config_.max_tpdo_age_ns) {
      availability(fault::kTpdoStale, tick.tick, index, age_s(frame.now_ns, d.last_tpdo_ns),
                   available);
    }
    const bool enabled = d.state == hal::DriveState::operation_enabled;
    if (state_ == SafetyState::running && enabled_since_start_[wi] && !enabled) {
      latch(fault::kDriveDropout, tick.tick, index, static_cast<double>(static_cast<int>(d.state)));
    }
    if (state_ == SafetyState::running && enabled) enabled_since_start_[wi] = true;
    if (!enabled) all_enabled = false;
  }
  drives_enabled_ = all_enabled;
  if (state_ == SafetyState::running && !all_enabled) {
    if (++not_enabled_ticks_ > config_.drive_enable_grace_ticks) {
      for (int w = 0; w < hal::kWheels; ++w) {
        const hal::DriveStatus& d = frame.base.drive[static_cast<std::size_t>(w)];
        if (d.state != hal::DriveState::operation_enabled) {
          latch(fault::kDriveNotEnabled, tick.tick, kWheelIndexBase + w,
                static_cast<double>(static_cast<int>(d.state)));
        }
      }
    }
  } else {
    not_enabled_ticks_ = 0;
  }
  if (fault_count_ > before) drive_level_fault_ = true;
}

void SafetyMonitor::check_estimate(const StateEstimate& estimate, const SafetyTick& tick) {
  const SafetyConfig& c = config_;
  if (estimate.filter_ready) {
    const est::Sample& s = estimate.sample;
    bool finite = true;
    for (float v : s) finite = finite && std::isfinite(v);
    for (double p : estimate.table_position_m) finite = finite && std::isfinite(p);
    if (!finite) {
      latch(fault::kEstimate, tick.tick, -1, kNaN);
    } else {
      const double vx = static_cast<double>(s[0]);
      const double vy = static_cast<double>(s[1]);
      const double vz = static_cast<double>(s[2]);
      const double ax = static_cast<double>(s[3]);
      const double ay = static_cast<double>(s[4]);
      const double az = static_cast<double>(s[5]);
      const double v = std::sqrt(vx * vx + vy * vy + vz * vz);
      const double acc = std::sqrt(ax * ax + ay * ay + az * az);
      if (v > c.max_table_speed_mps) latch(fault::kEstimate, tick.tick, 0, v);
      if (acc > c.max_table_accel_mps2) latch(fault::kEstimate, tick.tick, 1, acc);
    }
  }
  prediction_bad_run_ = tick.prediction_ok ? 0 : prediction_bad_run_ + 1;
  if (c.max_prediction_invalid_ticks > 0 && prediction_bad_run_ >= c.max_prediction_invalid_ticks) {
    latch(fault::kPrediction, tick.tick, -1, prediction_bad_run_);
  }
  write_fail_run_ = tick.write_failed ? write_fail_run_ + 1 : 0;
  if (c.max_consecutive_write_failures > 0 && write_fail_run_ >= c.max_consecutive_write_failures) {
    latch(fault::kWriteFailed, tick.tick, -1, write_fail_run_);
  }
  if (tick.write_refused) latch(fault::kCommandRefused, tick.tick, -1, 0.0);
  overrun_run_ = tick.overrun ? overrun_run_ + 1 : 0;
  if (c.max_consecutive_overruns > 0 && overrun_run_ >= c.max_consecutive_overruns) {
    latch(fault::kOverrun, tick.tick, -1, overrun_run_);
  }
}

bool SafetyMonitor::filter_command(const ControlOutput& cmd, const SafetyTick& tick) {
  const SafetyConfig& c = config_;
  bool finite = true;
  for (std::size_t a = 0; a < hal::kArms; ++a) {
    finite = finite && finite_all(cmd.arm[a].position_rad) &&
             finite_all(cmd.arm[a].stiffness_nm_per_rad) &&
             finite_all(cmd.arm[a].damping_nms_per_rad);
  }
  for (double w : cmd.wheels.velocity_radps) finite = finite && std::isfinite(w);
  if (!finite) {
    latch(fault::kNonFiniteCommand, tick.tick, -1, kNaN);
    return false;
  }
  bool clamped = false;
  for (std::size_t a = 0; a < hal::kArms; ++a) {
    hal::JointCommand& o = out_.arm[a];
    o = cmd.arm[a];
    for (std::size_t j = 0; j < hal::kJointsPerArm; ++j) {
      const double lo = c.joint_lower_rad[j] + c.joint_position_margin_rad;
      const double hi = c.joint_upper_rad[j] - c.joint_position_margin_rad;
      const double q = std::clamp(o.position_rad[j], lo, hi);
      const double k = std::clamp(o.stiffness_nm_per_rad[j], 0.0, c.max_stiffness_nm_per_rad);
      const double d = std::clamp(o.damping_nms_per_rad[j], 0.0, c.max_damping_nms_per_rad);
      clamped = clamped || q != o.position_rad[j] || k != o.stiffness_nm_per_rad[j] ||
                d != o.damping_nms_per_rad[j];
      o.position_rad[j] = q;
      o.stiffness_nm_per_rad[j] = k;
      o.damping_nms_per_rad[j] = d;
    }
  }
  // Uniform scaling keeps the direction of the base motion when one wheel would exceed its limit.
  double peak = 0.0;
  for (double w : cmd.wheels.velocity_radps) peak = std::max(peak, std::fabs(w));
  const double scale = peak > c.max_wheel_speed_radps ? c.max_wheel_speed_radps / peak : 1.0;
  clamped = clamped || scale < 1.0;
  // Until every drive reports operation_enabled the set-points stay zero, so no drive starts
  // with a velocity step when it finally enables.
  std::array<double, hal::kWheels> want{};
  for (std::size_t w = 0; w < hal::kWheels; ++w) {
    want[w] = drives_enabled_ ? cmd.wheels.velocity_radps[w] * scale : 0.0;
  }
  // The commanded rate, not only the magnitude: from what was sent last, each wheel moves at
  // most max_wheel_accel_radps2 times the measured time since; one factor for all four keeps
  // the direction of the change. A controller that behaves never reaches it (it is above what
  // the controller's own acceleration limits allow).
  if (c.max_wheel_accel_radps2 > 0.0) {
    const double dt = std::max(static_cast<double>(now_ns_ - last_sent_ns_) * 1e-9, c.period_s);
    const double allowed = c.max_wheel_accel_radps2 * dt;
    double step = 0.0;
    for (std::size_t w = 0; w < hal::kWheels; ++w) {
      step = std::max(step, std::fabs(want[w] - out_.wheels.velocity_radps[w]));
    }
    if (step > allowed) {
      const double k = allowed / step;
      for (std::size_t w = 0; w < hal::kWheels; ++w) {
        want[w] = out_.wheels.velocity_radps[w] + k * (want[w] - out_.wheels.velocity_radps[w]);
      }
      clamped = true;
    }
  }
  out_.wheels.velocity_radps = want;
  out_.wheels.request = hal::DriveRequest::enable;
  out_.commands_clamped = clamped;
  return true;
}

void SafetyMonitor::hold_arms(const std::array<hal::JointArray, hal::kArms>& q) {
  for (std::size_t a = 0; a < hal::kArms; ++a) {
    hal::JointCommand& o = out_.arm[a];
    o.damping_nms_per_rad = config_.hold_damping_nms_per_rad;
    if (have_good_q_[a]) {
      for (std::size_t j = 0; j < hal::kJointsPerArm; ++j) {
        const double lo = config_.joint_lower_rad[j] + config_.joint_position_margin_rad;
        const double hi = config_.joint_upper_rad[j] - config_.joint_position_margin_rad;
        o.position_rad[j] = std::clamp(q[a][j], lo, hi);
      }
      o.stiffness_nm_per_rad = config_.hold_stiffness_nm_per_rad;
    } else {
      o.stiffness_nm_per_rad = hal::JointArray{};  // no pose known: damping only
    }
  }
}

void SafetyMonitor::enter_stop(bool for_fault) {
  // Ramp from what was last sent, not from what the controller wants now.
  ramp_from_radps_ = out_.wheels.velocity_radps;
  stop_start_ns_ = now_ns_;
  ramp_zero_sent_ = false;
  hold_q_ = last_good_q_;
  stop_for_fault_ = for_fault;
  state_ = SafetyState::safe_stop;
}

void SafetyMonitor::enter_fault(hal::DriveRequest request, bool capture_hold) {
  if (capture_hold) hold_q_ = last_good_q_;
  fault_request_ = request;
  state_ = SafetyState::fault;
}

bool SafetyMonitor::start() {
  if (state_ != SafetyState::ready) return false;
  state_ = SafetyState::running;
  not_enabled_ticks_ = 0;
  enabled_since_start_ = {};
  return true;
}

void SafetyMonitor::request_stop() {
  if (state_ == SafetyState::running || state_ == SafetyState::ready) {
    stop_requested_ = true;
  }
}

bool SafetyMonitor::reset() {
  if (state_ != SafetyState::fault && !(state_ == SafetyState::safe_stop && out_.stop_complete)) {
    return false;
  }
  faults_ = {};
  fault_count_ = 0;
  faults_dropped_ = 0;
  not_enabled_ticks_ = 0;
  overrun_run_ = 0;
  write_fail_run_ = 0;
  prediction_bad_run_ = 0;
  ring_count_ = 0;
  stop_requested_ = false;
  stop_for_fault_ = false;
  drive_level_fault_ = false;
  state_ = SafetyState::init;
  out_.stop_complete = false;
  return true;
}

const SafetyOutput& SafetyMonitor::step(const SensorFrame& frame, const StateEstimate& estimate,
                                        const ControlOutput& command, const SafetyTick& tick) {
  new_faults_ = 0;
  now_ns_ = frame.now_ns;
  out_.commands_clamped = false;
  bool available = true;
  check_arms(frame, estimate, command.lift_m, tick, available);
  check_base(frame, estimate, tick, available);
  check_drives(frame, tick, available);
  check_estimate(estimate, tick);

  const bool faulted = fault_count_ > 0;
  switch (state_) {
    case SafetyState::init:
    case SafetyState::ready:
      if (faulted) {
        enter_fault(hal::DriveRequest::disable, true);  // nothing is moving: just keep drives off
      } else if (stop_requested_) {
        stop_requested_ = false;
        enter_stop(false);
        ramp_zero_sent_ = true;  // nothing moves: the stop is complete, drives stay off
      } else {
        state_ = available ? SafetyState::ready : SafetyState::init;
      }
      break;
    case SafetyState::running:
      if (faulted && drive_level_fault_) {
        enter_fault(hal::DriveRequest::quick_stop, true);
      } else if (faulted) {
        enter_stop(true);
      } else if (stop_requested_) {
        stop_requested_ = false;
        enter_stop(false);
      } else if (!filter_command(command, tick)) {
        enter_stop(true);
      }
      break;
    case SafetyState::safe_stop:
      // A drive failing during the ramp: from here on all four brake together.
      if (drive_level_fault_) enter_fault(hal::DriveRequest::quick_stop, false);
      break;
    case SafetyState::fault:
      break;
  }

  switch (state_) {
    case SafetyState::init:
    case SafetyState::ready:
      // Arms follow their measured pose (damping only in effect); drives stay off, and drives
      // still reporting a fault in init get the CiA 402 fault reset.
      hold_arms(last_good_q_);
      out_.wheels.velocity_radps = {};
      out_.wheels.request = (state_ == SafetyState::init && drive_fault_seen_)
                                ? hal::DriveRequest::fault_reset
                                : hal::DriveRequest::disable;
      out_.stop_complete = false;
      break;
    case SafetyState::running:
      break;  // filter_command wrote the output
    case SafetyState::safe_stop:
      hold_arms(hold_q_);
      if (!ramp_zero_sent_) {
        // Measured time, so late ticks do not stretch the stop: this tick's command holds until
        // the next one, one period on.
        const std::int64_t elapsed = now_ns_ - stop_start_ns_ + period_ns_;
        const double k = elapsed >= ramp_ns_
                             ? 0.0
                             : 1.0 - static_cast<double>(elapsed) / static_cast<double>(ramp_ns_);
        ramp_zero_sent_ = k == 0.0;
        for (std::size_t w = 0; w < hal::kWheels; ++w) {
          out_.wheels.velocity_radps[w] = ramp_from_radps_[w] * k;
        }
        out_.wheels.request = hal::DriveRequest::enable;  // the drives must follow the ramp
        out_.stop_complete = false;
      } else {
        out_.wheels.velocity_radps = {};
        if (stop_for_fault_ || fault_count_ > 0) {
          enter_fault(hal::DriveRequest::quick_stop, false);
          out_.wheels.request = hal::DriveRequest::quick_stop;
        } else {
          out_.wheels.request = hal::DriveRequest::disable;
        }
        out_.stop_complete = true;
      }
      break;
    case SafetyState::fault:
      hold_arms(hold_q_);
      out_.wheels.velocity_radps = {};
      out_.wheels.request = fault_request_;
      out_.stop_complete = true;
      break;
  }
  out_.state = state_;
  out_.new_faults = new_faults_;
  last_sent_ns_ = now_ns_;
  return out_;
}

}  // namespace tandem::ctrl
