#pragma once
// The control laws. `follow` is the paper's: both arms hold, with low joint impedance, the joint
// pose they had at the start; the human displaces the grippers through the table, and the base
// moves by the measured displacement (gain * displacement, saturated and rate-limited) so the
// arms return to their start pose. `intent` adds the predicted team velocity as a base velocity
// feed-forward, which removes the steady-state displacement (= interaction force) that a pure
// feedback law needs to move at all. `preview` plans that feed-forward over the whole predicted
// horizon (control/preview.hpp), so it changes before a predicted change of velocity arrives.
// Untrustworthy predictions fall back to `follow`.
// Allocation-free; step() never throws.
#include <array>
#include <cstdint>

#include "control/arm_lift.hpp"
#include "control/energy_tank.hpp"
#include "control/state_estimator.hpp"
#include "estimator/types.hpp"
#include "hal/arm_joints.hpp"
#include "hal/wheel_base.hpp"
#include "model/mecanum.hpp"

namespace tandem::ctrl {

enum class ControlMode : std::uint8_t { follow, intent, preview };
const char* to_string(ControlMode mode);

enum class FallbackReason : std::uint8_t {
  none,
  no_prediction,     // predictor not ready yet (window filling) or no rows given
  estimate_invalid,  // the measurement to compare against is not valid
  non_finite,        // a used prediction value is NaN/inf
  out_of_range,      // predicted speed above ff_max_speed_mps
  disagreement,      // predicted velocity too far from the measured one
};
const char* to_string(FallbackReason reason);

struct ControllerConfig {
  ControlMode mode = ControlMode::follow;
  // Joint impedance of the hold, per joint, identical for both arms (hal::JointCommand).
  hal::JointArray stiffness_nm_per_rad{30.0, 30.0, 20.0, 20.0, 8.0, 8.0, 4.0};
  hal::JointArray damping_nms_per_rad{3.0, 3.0, 2.0, 2.0, 0.8, 0.8, 0.4};
  // Base velocity per unit displacement [1/s]: 1/gain is the time constant of the restore, and
  // following at speed v needs a standing displacement of v / gain (keep that below the safety
  // monitor's max_gripper_displacement_m at max_speed_mps: 0.8 / 4 = 0.2 m < 0.25 m).
  double gain_xy_per_s = 4.0;
  double gain_yaw_per_s = 3.0;
  // Displacements smaller than this produce no motion (sensor noise must not creep the base).
  double deadband_m = 0.002;
  double deadband_rad = 0.005;
  // Limits of the base command. They are applied as ONE common scale factor on the whole twist
  // (vx, vy, wz), never per component: the follow twist is a rigid motion about the handle, and
  // cutting only wz (or only (vx, vy)) moves the instantaneous centre of rotation, so the base
  // slides sideways while it turns too slowly and swings the grippers off their start pose.
  double max_speed_mps = 0.8;  // |(vx, vy)| of the base command
  double max_yaw_rate_radps = 0.8;
  // Peak |wheel velocity| of mecanum_inverse(twist). The safety monitor clamps the wheels to
  // its own max_wheel_speed_radps by a uniform scale; commanding within this limit (set it <=
  // that clamp) keeps the command the base executes equal to the one the rate limiter tracks.
  // Default: the safety monitor's default clamp (SafetyConfig::max_wheel_speed_radps).
  double max_wheel_speed_radps = 15.0;
  double max_accel_mps2 = 1.0;  // |change of (vx, vy)| per second
  double max_yaw_accel_radps2 = 2.0;
  double period_s = est::kSamplePeriodS;
  model::MecanumGeometry geometry{};

  // intent mode: feed-forward = ff_gain * mean of the predicted (vx, vy) over rows
  // [ff_horizon_steps - ff_window_steps, ff_horizon_steps) (1-based: steps ahead), world frame.
  double ff_gain = 1.0;
  int ff_horizon_steps = 10;  // 1..est::kHorizon
  int ff_window_steps = 5;    // 1..ff_horizon_steps
  // preview mode: the plan's cost of a velocity change per step, lambda (control/preview.hpp),
  // over all est::kHorizon predicted steps; ff_gain, ff_max_speed_mps, ff_max_disagreement_mps
  // and the tank apply as in intent mode.
  double preview_smoothing = 100.0;
  double ff_max_speed_mps = 1.5;
  double ff_max_disagreement_mps = 0.5;  // |predicted - measured (vx, vy)|
  // Bounds the energy the intent terms deliver to the person (energy_tank.hpp); intent mode.
  EnergyTankConfig tank{};
  // intent and preview modes: the arms' hold follows a carried vertical force (arm_lift.hpp),
  // and its prediction term the same rows as the base feed-forward, paid from the same tank. In
  // a fallback the force term goes on.
  ArmLiftConfig lift{};
};

// Returns nullptr when the config is usable, else "field: expected ..." (a string literal).
const char* validate(const ControllerConfig& config);

struct ControlOutput {
  std::array<hal::JointCommand, hal::kArms> arm{};
  hal::WheelCommand wheels{};

  model::BaseTwist twist_cmd{};    // base frame, after saturation and rate limiting (= wheels)
  model::BaseTwist feedback{};     // base frame, gain * displacement (after deadband)
  model::BaseTwist feedforward{};  // base frame, ff_gain * prediction (zero when not used)
  // Base frame: the base translation (x, y) that restores the handle's start pose given the
  // yaw below (= mean gripper displacement when the yaw is zero); z = mean gripper z displacement.
  Vec3 displacement_m{};
  double yaw_displacement_rad = 0.0;
  // Base-frame z of the arms' hold target above the start pose (arm_lift.hpp): the safety
  // monitor measures the grippers' displacement from the hold, not from the start.
  double lift_m = 0.0;
  bool saturated = false;     // speed limit cut the command this tick
  bool rate_limited = false;  // acceleration limit cut the command this tick

  // The tank on the person-robot port (intent mode; its books are kept in follow mode too).
  // feedforward above is after the tank's scale.
  EnergyTankState tank{};
  bool feedforward_used = false;
  bool fallback = false;  // intent or preview mode, feed-forward refused this tick
  FallbackReason fallback_reason = FallbackReason::none;
  std::uint64_t fallback_ticks = 0;   // ticks in fallback since reset()
  std::uint64_t fallback_events = 0;  // transitions from feed-forward to fallback since reset()
};

// Peak |wheel velocity| that the speed and yaw-rate limits alone allow: (|vx| + |vy| <=
// sqrt(2) * max_speed) + (half_length + half_width) * max_yaw_rate, over the wheel radius. A
// safety wheel clamp below this cuts commands the controller believes it sends.
double envelope_wheel_speed_radps(const ControllerConfig& config);

// True when rows [0, steps) of the prediction are all finite (what the safety monitor is told).
bool prediction_finite(const est::Prediction& prediction, int steps);

class Controller {
 public:
  explicit Controller(const ControllerConfig& config);

  // Base command back to zero, counters cleared (the joint hold comes from the estimate).
  void reset();
  void set_mode(ControlMode mode) { config_.mode = mode; }
  ControlMode mode() const { return config_.mode; }
  const ControllerConfig& config() const { return config_; }

  // One tick. `prediction_steps` = how many rows of `prediction` are fresh this tick (0 = none,
  // e.g. while the window fills). The arms hold estimate.reference_q_rad; until the estimate has
  // a reference no pose is known, so the arm commands carry zero stiffness (damping only) and the
  // base command ramps to zero.
  const ControlOutput& step(const StateEstimate& estimate, const est::Prediction& prediction,
                            int prediction_steps);
  const ControlOutput& output() const { return out_; }
  // What the base was really commanded this tick (the safety monitor's output). When it differs
  // from this controller's command (not running, drives not yet enabled, a clamp, a stop), the
  // rate limiter continues from it, so the next command that goes through starts where the
  // wheels are and never steps.
  void commanded(const hal::WheelCommand& sent);
  // What the arms were really commanded this tick, and whether the robot is running. While it is
  // not this controller's hold (a clamp cuts it), the lift stands still: its force error is then
  // no measure of the hold, and integrating it would run the hold away from the arms. While the
  // robot is not running (a stop holds the measured pose) the lift rests at 0, so the next start
  // does not step to a stale hold.
  void arms_commanded(const std::array<hal::JointCommand, hal::kArms>& sent, bool running);

 private:
  // intent: the mean of the configured slice; preview: the plan's first step. false with
  // out_.fallback_reason set when the prediction cannot be used.
  bool trusted_feedforward(const StateEstimate& estimate, const est::Prediction& prediction,
                           int prediction_steps, double& vx_world, double& vy_world,
                           double& vz_world);

  ControllerConfig config_;
  EnergyTank tank_;
  ArmLift lift_;
  ControlOutput out_{};
  model::BaseTwist last_cmd_{};
  bool was_fallback_ = false;
  bool arms_followed_ = true;  // the last tick's arm commands went out as this controller sent them
  bool robot_running_ = true;  // the safety monitor was running on the last tick
  // preview: the last feed-forward sent, world frame, before the gain and the tank (the plan's u_0)
  double preview_vx_world_ = 0.0;
  double preview_vy_world_ = 0.0;
};

}  // namespace tandem::ctrl
