#pragma once
// The arms' share of a partner's work: they lift and lower with the person and keep carrying
// what they carried. The base cannot move in z, so without this a lift is carried by the arms'
// joint springs alone: the person lifts against their stiffness (and, through the arm's coupled
// Cartesian stiffness, against a push along x), and the vertical deflection takes up most of the
// safety monitor's gripper displacement limit before the walk starts.
//
// The law (intent and preview modes): the hold target is the start pose raised by lift_m along
// base z, orientation kept, and
//   d lift / dt = gain * predicted vz + (F_carried - F_z) / (k_z * force_time_s)
// with F_z the grippers' vertical force on the table (from the joint efforts), F_carried the
// configured share of the weight the robot carries, and k_z the arms' vertical stiffness at the
// start pose. At rest F_z returns to F_carried: the robot keeps carrying its share however high
// the person holds the table. Following the measured height instead (lift = rise) sinks with the
// arms' sag until the springs are slack and hands the whole weight to the person: the robot-side
// force falls to zero, the load on the person does not. And a share captured from the force after
// start-up would be taken before the loading transient has settled (5 % low in the simulation).
// The force term needs no prediction and stays on in a fallback. It is a spring in series with a
// damper, so it only absorbs, and the tank is not credited with that: only the prediction's term
// is paid from the tank (with the base feed-forward) and scaled by it.
//
// The joint reference follows the hold target by one damped least-squares step per tick from
// where it was; the hold moves at most 2 m/s (10 mm per tick). The base follower
// reads x, y only. While the robot is not running the lift is at rest: lift 0, the start pose.
// Allocation-free; nothing here throws.
#include <array>

#include "control/state_estimator.hpp"
#include "hal/arm_joints.hpp"
#include "model/baxter_kinematics.hpp"

namespace tandem::ctrl {

struct ArmLiftConfig {
  bool enabled = false;  // false: the arms hold their start pose (the follower's, bit for bit)
  double gain = 1.0;     // of the predicted vz, in [0, 1]
  double carried_force_n = 0.0;  // F_carried: sum of both grippers' upward force on the table
  double force_time_s = 0.5;     // time constant of the return to the carried force
  // The hold stays within this of gripper height + F_carried / k_z (the deflection that carries
  // the share): the force is read from the joint efforts, and under a large horizontal
  // displacement that reading errs (open_long seed 6: 4 N low).
  double deflection_band_m = 0.05;
  double max_lift_m = 0.3;  // |lift_m| is clamped here (the arms' reach about the start)
  // Copied from the controller's, the estimator's and the safety monitor's config (not read from
  // the file twice): the reference stays this far inside the joint limits, where the safety
  // monitor would clamp it (and a clamped hold freezes the lift).
  hal::JointArray stiffness_nm_per_rad{30.0, 30.0, 20.0, 20.0, 8.0, 8.0, 4.0};
  double gripper_offset_m = 0.025;
  double joint_margin_rad = 0.02;
};

// Returns nullptr when the config is usable, else "field: expected ..." (a string literal).
const char* validate(const ArmLiftConfig& config);

class ArmLift {
 public:
  explicit ArmLift(const ArmLiftConfig& config) : config_(config) {}

  void reset();
  // Back to lift 0 and the start pose (the robot stopped: a stop holds the measured pose, and the
  // next start must not step to a stale hold). The start pose and k_z are kept.
  void rest();
  // The force term's rate this tick (m/s); 0 without a load.
  double force_rate_mps(const StateEstimate& estimate) const;
  // The prediction's term (m/s), gain * vz; 0 without a load or a prediction (NaN).
  double prediction_rate_mps(const StateEstimate& estimate, double predicted_vz_mps) const;
  // The hold moves by rate_mps * dt_s (clamped), then the joint reference is stepped toward it.
  // A new start pose in the estimate (re-captured reference) restarts from it at lift 0.
  // active = false (follow mode, or the arms are not commanded with this hold): it stands still.
  // Without a load (|F_z| < a quarter of F_carried) it stands still; after 0.25 s of that the load
  // is lost, and half of F_carried must be felt again.
  void update(const StateEstimate& estimate, double rate_mps, double dt_s, bool active);

  const hal::JointArray& hold_q_rad(std::size_t arm) const { return hold_q_[arm]; }
  double lift_m() const { return lift_m_; }
  // F_z - F_carried: what the lift's motion works against (the tank's port). 0 when disabled or
  // without a valid reading.
  double force_error_z_n(const StateEstimate& estimate) const;
  double stiffness_z_n_per_m() const { return stiffness_z_n_per_m_; }
  const ArmLiftConfig& config() const { return config_; }

 private:
  void start(const StateEstimate& estimate);
  bool loaded(const StateEstimate& estimate) const;
  void step_reference();  // one least-squares step of the joint reference toward the hold

  ArmLiftConfig config_;
  bool have_start_ = false;
  std::array<hal::JointArray, hal::kArms> start_q_{};
  std::array<hal::JointArray, hal::kArms> hold_q_{};
  std::array<model::ArmPose, hal::kArms> start_pose_{};
  double stiffness_z_n_per_m_ = 0.0;
  double lift_m_ = 0.0;
  bool engaged_ = false;  // the arms have felt the table (see kEngageFraction)
  int light_ticks_ = 0;   // consecutive ticks without a load since engaged
};

}  // namespace tandem::ctrl
