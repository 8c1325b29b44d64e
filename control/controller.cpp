#include "control/controller.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "control/preview.hpp"

namespace tandem::ctrl {
namespace {

bool finite_nonneg(double v) {
  return std::isfinite(v) && v >= 0.0;
}
bool finite_pos(double v) {
  return std::isfinite(v) && v > 0.0;
}

// Shrinks a 2-vector by the deadband instead of cutting it, so the command is continuous at the
// deadband edge (no jump of gain * deadband when the displacement crosses it).
void deadband2(double& x, double& y, double band) {
  const double n = std::hypot(x, y);
  if (n <= band) {
    x = 0.0;
    y = 0.0;
    return;
  }
  const double k = (n - band) / n;
  x *= k;
  y *= k;
}

double deadband1(double v, double band) {
  if (std::fabs(v) <= band) return 0.0;
  return v > 0.0 ? v - band : v + band;
}

// Largest k in (0, 1] with k * |v| <= limit (1 when |v| is already within it).
double fit(double magnitude, double limit) {
  return magnitude > limit ? limit / magnitude : 1.0;
}

double peak_abs(const model::WheelSpeeds& w) {
  double peak = 0.0;
  for (double v : w) peak = std::max(peak, std::fabs(v));
  return peak;
}

}  // namespace

const char* to_string(ControlMode mode) {
  switch (mode) {
    case ControlMode::follow:
      return "follow";
    case ControlMode::intent:
      return "intent";
    case ControlMode::preview:
      return "preview";
  }
  return "unknown";
}

const char* to_string(FallbackReason reason) {
  switch (reason) {
    case FallbackReason::none:
      return "none";
    case FallbackReason::no_prediction:
      return "no_prediction";
    case FallbackReason::estimate_invalid:
      return "estimate_invalid";
    case FallbackReason::non_finite:
      return "non_finite";
    case FallbackReason::out_of_range:
      return "out_of_range";
    case FallbackReason::disagreement:
      return "disagreement";
  }
  return "unknown";
}

const char* validate(const ControllerConfig& c) {
  for (double k : c.stiffness_nm_per_rad) {
    if (!finite_nonneg(k)) return "stiffness_nm_per_rad: expected 7 finite numbers >= 0";
  }
  for (double d : c.damping_nms_per_rad) {
    if (!finite_nonneg(d)) return "damping_nms_per_rad: expected 7 finite numbers >= 0";
  }
  if (!finite_nonneg(c.gain_xy_per_s)) return "gain_xy_per_s: expected a finite number >= 0";
  if (!finite_nonneg(c.gain_yaw_per_s)) return "gain_yaw_per_s: expected a finite number >= 0";
  if (!finite_nonneg(c.deadband_m)) return "deadband_m: expected a finite number >= 0";
  if (!finite_nonneg(c.deadband_rad)) return "deadband_rad: expected a finite number >= 0";
  if (!finite_pos(c.max_speed_mps)) return "max_speed_mps: expected a finite number > 0";
  if (!finite_pos(c.max_yaw_rate_radps)) return "max_yaw_rate_radps: expected a finite number > 0";
  if (!finite_pos(c.max_wheel_speed_radps))
    return "max_wheel_speed_radps: expected a finite number > 0";
  if (!finite_pos(c.max_accel_mps2)) return "max_accel_mps2: expected a finite number > 0";
  if (!finite_pos(c.max_yaw_accel_radps2))
    return "max_yaw_accel_radps2: expected a finite number > 0";
  if (!finite_pos(c.period_s)) return "period_s: expected a finite number > 0";
  if (!valid(c.geometry)) return "geometry: expected finite positive wheel radius and half sizes";
  if (!finite_nonneg(c.ff_gain) || c.ff_gain > 2.0) return "ff_gain: expected a number in [0, 2]";
  if (c.ff_horizon_steps < 1 || c.ff_horizon_steps > est::kHorizon)
    return "ff_horizon_steps: expected an integer in [1, 50]";
  if (c.ff_window_steps < 1 || c.ff_window_steps > c.ff_horizon_steps)
    return "ff_window_steps: expected an integer in [1, ff_horizon_steps]";
  if (!finite_nonneg(c.preview_smoothing) || c.preview_smoothing > 1e6)
    return "preview_smoothing: expected a number in [0, 1e6]";
  if (!finite_pos(c.ff_max_speed_mps)) return "ff_max_speed_mps: expected a finite number > 0";
  if (!finite_pos(c.ff_max_disagreement_mps))
    return "ff_max_disagreement_mps: expected a finite number > 0";
  if (const char* e = validate(c.tank)) return e;
  if (const char* e = validate(c.lift)) return e;
  return nullptr;
}

double envelope_wheel_speed_radps(const ControllerConfig& c) {
  const model::MecanumGeometry& g = c.geometry;
  return (std::sqrt(2.0) * c.max_speed_mps +
          (g.half_length_m + g.half_width_m) * c.max_yaw_rate_radps) /
         g.wheel_radius_m;
}

bool prediction_finite(const est::Prediction& prediction, int steps) {
  if (steps > est::kMaxHorizon) steps = est::kMaxHorizon;
  for (int h = 0; h < steps; ++h) {
    for (float v : prediction[static_cast<std::size_t>(h)]) {
      if (!std::isfinite(v)) return false;
    }
  }
  return true;
}

Controller::Controller(const ControllerConfig& config)
    : config_(config), tank_(config.tank), lift_(config.lift) {
  reset();
}

void Controller::reset() {
  tank_.reset();
  lift_.reset();
  out_ = ControlOutput{};
  out_.tank = tank_.state();
  last_cmd_ = model::BaseTwist{};
  was_fallback_ = false;
  arms_followed_ = true;
  robot_running_ = true;
  preview_vx_world_ = 0.0;
  preview_vy_world_ = 0.0;
}

void Controller::arms_commanded(const std::array<hal::JointCommand, hal::kArms>& sent,
                                bool running) {
  robot_running_ = running;
  arms_followed_ = true;
  for (std::size_t a = 0; a < hal::kArms; ++a) {
    arms_followed_ = arms_followed_ && sent[a].position_rad == out_.arm[a].position_rad &&
                     sent[a].stiffness_nm_per_rad == out_.arm[a].stiffness_nm_per_rad;
  }
}

void Controller::commanded(const hal::WheelCommand& sent) {
  if (sent.velocity_radps == out_.wheels.velocity_radps) return;  // exact: the usual case
  last_cmd_ = model::mecanum_forward(config_.geometry, sent.velocity_radps);
}

bool Controller::trusted_feedforward(const StateEstimate& estimate,
                                     const est::Prediction& prediction, int prediction_steps,
                                     double& vx_world, double& vy_world, double& vz_world) {
  FallbackReason& why = out_.fallback_reason;
  const bool preview = config_.mode == ControlMode::preview;
  // preview needs every step of the horizon; intent its slice.
  const int last = preview ? est::kHorizon : config_.ff_horizon_steps;
  const int first = preview ? 0 : config_.ff_horizon_steps - config_.ff_window_steps;
  if (prediction_steps < last) {
    why = FallbackReason::no_prediction;
    return false;
  }
  if (!estimate.valid) {
    why = FallbackReason::estimate_invalid;
    return false;
  }
  double sx = 0.0;
  double sy = 0.0;
  double sz = 0.0;
  for (int h = first; h < last; ++h) {
    const est::Sample& row = prediction[static_cast<std::size_t>(h)];
    for (float v : row) {
      if (!std::isfinite(v)) {
        why = FallbackReason::non_finite;
        return false;
      }
    }
    const double vx = static_cast<double>(row[0]);
    const double vy = static_cast<double>(row[1]);
    if (std::hypot(vx, vy) > config_.ff_max_speed_mps) {
      why = FallbackReason::out_of_range;
      return false;
    }
    sx += vx;
    sy += vy;
    sz += static_cast<double>(row[2]);
  }
  // The prediction (its mean over the rows used) must agree with the measurement. For preview
  // that is not the plan's output: after a fallback the plan ramps in from zero, and that ramp
  // must not count as disagreeing with a fast-moving table.
  vx_world = sx / (last - first);
  vy_world = sy / (last - first);
  vz_world = sz / (last - first);
  const double ex = vx_world - static_cast<double>(estimate.sample[0]);
  const double ey = vy_world - static_cast<double>(estimate.sample[1]);
  if (std::hypot(ex, ey) > config_.ff_max_disagreement_mps) {
    why = FallbackReason::disagreement;
    return false;
  }
  if (preview) {
    vx_world = preview_first(prediction, last, 0, preview_vx_world_, config_.preview_smoothing);
    vy_world = preview_first(prediction, last, 1, preview_vy_world_, config_.preview_smoothing);
  }
  return true;
}

const ControlOutput& Controller::step(const StateEstimate& estimate,
                                      const est::Prediction& prediction, int prediction_steps) {
  // Feedback: the base moves by the displacement the human imposed on the grippers, taken as the
  // planar rigid motion that maps the handle's start pose (p0, line yaw 0) onto its current pose
  // (p, dyaw): base rotation dyaw and base translation t = p - R(dyaw) p0. Using the mean
  // gripper displacement p - p0 alone would rotate the base about its own centre, swinging the
  // arms (mounted ahead of it) sideways by |p0| * dyaw, which the human then has to push back.
  double dx = 0.0;
  double dy = 0.0;
  double dyaw = 0.0;
  if (estimate.reference_set && estimate.arms_valid) {
    const auto& g = estimate.gripper_position_m;
    const double px = 0.5 * (g[0][0] + g[1][0]);
    const double py = 0.5 * (g[0][1] + g[1][1]);
    const double p0x = px - estimate.mean_displacement_m[0];
    const double p0y = py - estimate.mean_displacement_m[1];
    dyaw = estimate.yaw_displacement_rad;
    const double c = std::cos(dyaw);
    const double s = std::sin(dyaw);
    dx = px - (c * p0x - s * p0y);
    dy = py - (s * p0x + c * p0y);
  }
  out_.displacement_m = {dx, dy, estimate.reference_set ? estimate.mean_displacement_m[2] : 0.0};
  out_.yaw_displacement_rad = dyaw;
  deadband2(dx, dy, config_.deadband_m);
  dyaw = deadband1(dyaw, config_.deadband_rad);
  out_.feedback = model::BaseTwist{config_.gain_xy_per_s * dx, config_.gain_xy_per_s * dy,
                                   config_.gain_yaw_per_s * dyaw};

  // Feed-forward: the predicted team velocity (world) turned into the base frame.
  out_.feedforward = model::BaseTwist{};
  out_.feedforward_used = false;
  out_.fallback = false;
  out_.fallback_reason = FallbackReason::none;
  double lift_vz_mps = std::numeric_limits<double>::quiet_NaN();  // NaN: no prediction for it
  if (config_.mode != ControlMode::follow) {
    double vxw = 0.0;
    double vyw = 0.0;
    double vzw = 0.0;
    const bool used = trusted_feedforward(estimate, prediction, prediction_steps, vxw, vyw, vzw);
    // The plan starts where the last feed-forward left off: zero after a fallback, so it ramps in.
    preview_vx_world_ = used ? vxw : 0.0;
    preview_vy_world_ = used ? vyw : 0.0;
    if (used) {
      const double c = std::cos(estimate.base_pose.yaw_rad);
      const double s = std::sin(estimate.base_pose.yaw_rad);
      out_.feedforward.vx_mps = config_.ff_gain * (c * vxw + s * vyw);
      out_.feedforward.vy_mps = config_.ff_gain * (-s * vxw + c * vyw);
      out_.feedforward_used = true;
      was_fallback_ = false;
      // The base cannot follow z, so the measured vz must agree on its own as well.
      if (std::fabs(vzw - static_cast<double>(estimate.sample[2])) <=
          config_.ff_max_disagreement_mps) {
        lift_vz_mps = vzw;
      }
    } else {
      out_.fallback = true;
      ++out_.fallback_ticks;
      if (!was_fallback_) ++out_.fallback_events;
      was_fallback_ = true;
    }
  }

  const bool lift_active = config_.mode != ControlMode::follow && arms_followed_;
  const double lift_force_rate_mps = lift_active ? lift_.force_rate_mps(estimate) : 0.0;
  double lift_intent_rate_mps =
      lift_active ? lift_.prediction_rate_mps(estimate, lift_vz_mps) : 0.0;

  // The port's power: what each term's base velocity does against the force the grippers apply
  // to the table (planar; the lift's term below). The follower's is <= 0 by construction (it yields to the pull); the
  // intent term may only spend what the tank holds. No valid force reading: nothing is paid for.
  {
    const auto& f = estimate.gripper_force_n;
    const double fx = f[0][0] + f[1][0];
    const double fy = f[0][1] + f[1][1];
    const bool known = estimate.forces_valid && estimate.arms_valid;
    const double passive_w = known ? fx * out_.feedback.vx_mps + fy * out_.feedback.vy_mps : 0.0;
    // The lift's prediction term works against the vertical force less the carried share:
    // raising that share stores energy in the table's height, which comes back when it is
    // lowered. Its force term only absorbs and is not credited (arm_lift.hpp).
    const double intent_w =
        known ? fx * out_.feedforward.vx_mps + fy * out_.feedforward.vy_mps +
                    lift_.force_error_z_n(estimate) * lift_intent_rate_mps
              : (out_.feedforward_used ? std::numeric_limits<double>::quiet_NaN() : 0.0);
    const double scale = tank_.step(passive_w, intent_w, config_.period_s);
    out_.feedforward.vx_mps *= scale;
    out_.feedforward.vy_mps *= scale;
    lift_intent_rate_mps *= scale;
    out_.tank = tank_.state();
  }

  // Arms: hold the start pose, raised by the lift, with the configured (low) impedance.
  if (!robot_running_) lift_.rest();
  lift_.update(estimate, lift_force_rate_mps + lift_intent_rate_mps, config_.period_s, lift_active);
  out_.lift_m = lift_.lift_m();
  for (std::size_t a = 0; a < hal::kArms; ++a) {
    hal::JointCommand& j = out_.arm[a];
    j.damping_nms_per_rad = config_.damping_nms_per_rad;
    if (estimate.reference_set) {
      j.position_rad = lift_.hold_q_rad(a);
      j.stiffness_nm_per_rad = config_.stiffness_nm_per_rad;
    } else {
      j.stiffness_nm_per_rad = hal::JointArray{};
    }
  }

  model::BaseTwist want{out_.feedback.vx_mps + out_.feedforward.vx_mps,
                        out_.feedback.vy_mps + out_.feedforward.vy_mps, out_.feedback.wz_radps};
  if (!std::isfinite(want.vx_mps) || !std::isfinite(want.vy_mps) || !std::isfinite(want.wz_radps)) {
    want = model::BaseTwist{};  // the inputs were checked; this only keeps a NaN out of the limiter
  }
  // One scale for the whole twist (see ControllerConfig): it keeps the twist's instantaneous
  // centre of rotation, so a turn limited by max_yaw_rate is a slower turn about the same point.
  // mecanum_inverse is linear, so the wheel limit is one more factor of the same kind.
  double k = std::min(fit(std::hypot(want.vx_mps, want.vy_mps), config_.max_speed_mps),
                      fit(std::fabs(want.wz_radps), config_.max_yaw_rate_radps));
  k *= fit(k * peak_abs(model::mecanum_inverse(config_.geometry, want)),
           config_.max_wheel_speed_radps);
  out_.saturated = k < 1.0;
  want = model::BaseTwist{k * want.vx_mps, k * want.vy_mps, k * want.wz_radps};

  // The acceleration limits likewise scale the whole change of the twist, over the time that
  // really passed since the last command: the periods the estimator bridged after a late tick
  // (the wheels held the old set-point meanwhile). After a gap too long to bridge (history
  // reset) or before any sample, one period: the conservative choice.
  const int periods =
      !estimate.history_reset && estimate.new_samples > 1 ? estimate.new_samples : 1;
  const double dt_s = periods * config_.period_s;
  // The limit holds in the world frame, where the safety monitor (and the person) feel it: the
  // last command seen from the base frame as it is now, after turning by the measured yaw rate,
  // is the command that would not accelerate at all. Limiting the change in the base frame alone
  // let a turn add its centripetal part on top (rotate_ccw under an oscillating prediction:
  // base_accel_limit at 3 m/s^2 with 2.5 m/s^2 allowed).
  const double turn =
      std::isfinite(estimate.base_twist.wz_radps) ? -estimate.base_twist.wz_radps * dt_s : 0.0;
  const double ct = std::cos(turn);
  const double st = std::sin(turn);
  const double prev_vx = ct * last_cmd_.vx_mps - st * last_cmd_.vy_mps;
  const double prev_vy = st * last_cmd_.vx_mps + ct * last_cmd_.vy_mps;
  last_cmd_.vx_mps = prev_vx;
  last_cmd_.vy_mps = prev_vy;
  const double ddx = want.vx_mps - last_cmd_.vx_mps;
  const double ddy = want.vy_mps - last_cmd_.vy_mps;
  const double ddw = want.wz_radps - last_cmd_.wz_radps;
  const double r = std::min(fit(std::hypot(ddx, ddy), config_.max_accel_mps2 * dt_s),
                            fit(std::fabs(ddw), config_.max_yaw_accel_radps2 * dt_s));
  out_.rate_limited = r < 1.0;
  last_cmd_ = model::BaseTwist{last_cmd_.vx_mps + r * ddx, last_cmd_.vy_mps + r * ddy,
                               last_cmd_.wz_radps + r * ddw};
  out_.twist_cmd = last_cmd_;
  out_.wheels.velocity_radps = model::mecanum_inverse(config_.geometry, last_cmd_);
  out_.wheels.request = hal::DriveRequest::enable;
  return out_;
}

}  // namespace tandem::ctrl
