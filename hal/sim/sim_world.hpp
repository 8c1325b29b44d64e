#pragma once
// The simulated physical world around the controller: the mobile base, the table and the
// human leader, coupled to the two simulated arms. Advanced by the SimClock in fixed substeps.
//
// Frames: world z up, floor at z = 0. The mobile base moves in the plane (x, y, yaw); the URDF
// `base` frame of the arms sits arm_base_height_m above the base centre with the same heading.
//
// Base: kinematic. Its twist is mecanum FK (control/mecanum.hpp) of the four drives' actual
// wheel velocities (the CiA 402 drive emulators' velocity loops); forces from the table do not
// push it (the drives are stiff velocity servos).
//
// Table: a rigid body with x, y, z and yaw only (it stays level: roll/pitch moments are taken
// as reacted and are not simulated). Forces: gravity, two grasp spring-dampers (one per
// gripper endpoint, to points on the table's near edge), and the human at the far end.
//
// Human leader: an impedance (arm stiffness/damping) pulling the table's far-end point and
// heading toward where they would be if the table centre followed the dyad-motion library's
// leader intent (hal/sim/dyad_motion.hpp leader_at) or a recorded person's path
// (hal/sim/recorded_leader.hpp, yaw held at the start heading), plus a feed-forward carrying a share of
// the table's weight; the pull is capped at max_force_n (a person cannot pull harder).
// Start-up: the table is placed at the plan's start (x, y, yaw; z where the grippers hold it)
// and the system settles under gravity with time frozen (settle_s); then the human is
// re-anchored: their settled force becomes the constant feed-forward and the plan is shifted
// (x, y, z, yaw offsets, no rotation of the path) so that the intent starts exactly at the
// settled table. So a run starts at rest, with intent == table at t = 0.
//
// Arms: each gripper endpoint's world pose is base pose * URDF FK; the grasp spring force on
// the gripper enters the arm as joint torques tau = J^T F (J: base-frame gripper Jacobian).
//
// Integration: semi-implicit Euler with one step per clock substep, all forces from the state
// at the start of the step; no allocation, deterministic.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <variant>

#include "hal/canopen/drive_emulator.hpp"
#include "hal/sim/arm_plant.hpp"
#include "hal/sim/dyad_motion.hpp"
#include "hal/sim/recorded_leader.hpp"
#include "hal/sim/sim_clock.hpp"
#include "hal/sim/state_hash.hpp"
#include "model/baxter_kinematics.hpp"
#include "model/mecanum.hpp"

namespace tandem::sim {

struct TableConfig {
  double mass_kg = 10.0;
  double length_m = 1.2;  // robot -> human
  double width_m = 0.7;
  // The table's near edge sits this far in front of the grippers' mid-point at start; the
  // grasp points are wherever the grippers are then (so the springs start relaxed).
  double grasp_inset_m = 0.03;
  double grasp_stiffness_n_per_m = 10000.0;
  double grasp_damping_ns_per_m = 100.0;
  double gravity_mps2 = 9.81;
};

struct HumanConfig {
  double stiffness_n_per_m = 600.0;  // human arm impedance, literature range 200-1000 N/m
  double damping_ns_per_m = 80.0;
  double yaw_stiffness_nm_per_rad = 60.0;
  double yaw_damping_nms_per_rad = 8.0;
  double weight_share = 0.5;  // fraction of the table's weight the human carries
  double max_force_n = 150.0;
  double hold_inset_m = 0.03;  // far-end hold point inside the far edge
};

struct WorldGeometry {
  double arm_base_height_m = 0.9;  // URDF base frame above the floor
  double gripper_offset_m = model::kGripperOffsetShortM;
  model::MecanumGeometry base{};
};

struct WorldConfig {
  TableConfig table{};
  HumanConfig human{};
  WorldGeometry geometry{};
  // Before time starts, the table, the arms (base still) and the human are integrated this long
  // so that run starts at rest under gravity instead of with a sagging transient.
  double settle_s = 2.0;
  double settle_step_s = 0.0005;
};

const char* validate(const WorldConfig& config);

// Arm configuration in which both grippers (gripper_offset 0.025 m) point down and hold the
// table's near edge 0.75 m in front of the URDF base, 0.25 m either side of the centre line,
// 0.05 m below the base frame; joints are mid-range, away from singularities. Left is the
// mirror of right (s0, e0, w0, w2 negated).
model::JointVector nominal_arm_configuration(model::Arm arm);

struct PlanarPose {
  double x_m = 0, y_m = 0, yaw_rad = 0;
};

struct TableState {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  // table centre, world
  double yaw_rad = 0;
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();
  double yaw_rate_radps = 0;
  Eigen::Vector3d acceleration_mps2 = Eigen::Vector3d::Zero();  // over the last step
  double yaw_acc_radps2 = 0;
};

// Where the human leader wants the table to go: a dyad-motion plan or a recorded path.
using LeaderPath = std::variant<TrialPlan, RecordedLeader>;

class SimWorld final : public SimClock::Listener {
 public:
  // `wheels`: the four drives in hal::WheelBase order; a null entry is a wheel that never
  // turns. `path` is copied (start-up allocation). The base is placed so the table, held at the
  // arms' current grasp pose, starts at the path's plan().start (x, y, yaw).
  // `plan_delay_ns`: the world runs from start_ns, the leader's path from start_ns +
  // plan_delay_ns; until then the human holds the start (a robot whose drives just came up
  // takes the table's weight, and its operator arms it, before the person walks off).
  // `settle`: now (in the constructor: the lockstep simulator, whose clock waits), or
  // in_slices: settle_some() from the caller's loop, which keeps serving its drives meanwhile
  // (tandem-drive-sim: 4000 settle steps at once stalled its buses for 1.25 s under TCG),
  // then restart_clock() at the time it finished.
  enum class Settle { now, in_slices };
  SimWorld(const WorldConfig& config, ArmPlant& arms,
           const std::array<const canopen::DriveEmulator*, model::kMecanumWheels>& wheels,
           LeaderPath path, std::int64_t start_ns, std::int64_t plan_delay_ns = 0,
           Settle settle = Settle::now);
  SimWorld(const SimWorld&) = delete;  // plant_ may point at its own held_
  SimWorld& operator=(const SimWorld&) = delete;

  // Up to `max_steps` more settle steps; true once settled (then the human is re-anchored and
  // the settled table's torques handed to the arms). In slices the arms are held as they were
  // at construction (the lockstep settle's frozen time: the drive side's plants would otherwise
  // sag under the table for real while it settles). Do not advance_to() before.
  bool settle_some(int max_steps);
  bool settled() const { return settled_; }
  // The world's time restarts at `now_ns`, the path's t = 0 at now_ns + plan_delay_ns.
  void restart_clock(std::int64_t now_ns);

  void advance_to(std::int64_t now_ns) override;

  // --- ground truth ----------------------------------------------------------------------
  const TableState& table() const { return table_; }
  const PlanarPose& base_pose() const { return base_; }
  const model::BaseTwist& base_twist() const { return twist_; }  // base frame
  // Gripper endpoint in the world, and the force the table exerts on it (world frame).
  const Eigen::Vector3d& gripper_position_m(int arm) const { return grip_pos_[idx(arm)]; }
  const Eigen::Vector3d& interaction_force_n(int arm) const { return grip_force_[idx(arm)]; }
  // Length of the grasp spring (0 when the table sits exactly in the gripper).
  double grasp_stretch_m(int arm) const { return stretch_[idx(arm)]; }
  // Force and yaw torque the human applies to the table (world frame).
  const Eigen::Vector3d& human_force_n() const { return human_force_; }
  double human_torque_nm() const { return human_torque_; }
  // The human's power into the table (W): their force on the velocity of the point they hold
  // plus their torque on the yaw rate. Positive while they drive the table (and through it the
  // robot), negative while the table pushes them back.
  double human_power_w() const;
  // World velocity of the point of the base that is now at `point_m` (world): the base's true
  // rigid-body motion there, planar (z = 0).
  Eigen::Vector3d base_point_velocity_mps(const Eigen::Vector3d& point_m) const;
  // The leader's intent for the table centre at the current time, in world coordinates
  // (the plan plus the start-up offsets): what a perfect follower would do.
  TablePose human_intent() const { return human_intent_at(elapsed_s()); }
  // The same at any time since the start (e.g. the plan's end: the goal).
  TablePose human_intent_at(double t_s) const;
  // The table centre and the leader's intended velocity for it, in the base frame, from ground
  // truth on both sides (true base pose, true table centre, the intent): what a metric of how
  // well the base follows compares the base's motion with, free of odometry drift.
  struct InBase {
    double x_m = 0, y_m = 0, vx_mps = 0, vy_mps = 0;
  };
  InBase intent_in_base_frame() const;
  // How far the table is from the goal (the intent at the plan's end; the plan is anchored
  // where the table settled): planar distance, and heading error wrapped to [0, pi].
  double goal_error_m() const;
  double goal_yaw_error_rad() const;
  // The dyad-motion plan, or for a recorded path its motionless stand-in (start, duration).
  const TrialPlan& plan() const;
  bool recorded_leader() const { return std::holds_alternative<RecordedLeader>(path_); }
  double elapsed_s() const;  // since the path's t = 0 (< 0 during plan_delay_ns)

  // --- fault / disturbance hooks ---------------------------------------------------------
  void set_human_engaged(bool engaged) { human_engaged_ = engaged; }
  bool human_engaged() const { return human_engaged_; }
  // An extra force on the table centre (world frame) until `until_ns` (a bump, a third person).
  void set_external_force(const Eigen::Vector3d& force_n, std::int64_t until_ns);

  void hash_into(StateHash& h) const;
  const WorldConfig& config() const { return config_; }

 private:
  // The arms as they were when the sliced settle began; step() keeps the torques.
  class HeldArms final : public ArmPlant {
   public:
    void hold(const ArmPlant& arms);
    const model::JointVector& position_rad(int arm) const override { return q_[idx(arm)]; }
    const model::JointVector& velocity_radps(int arm) const override { return qd_[idx(arm)]; }
    void step(double dt_s, const std::array<model::JointVector, hal::kArms>& tau_nm) override;
    const std::array<model::JointVector, hal::kArms>& torque_nm() const { return tau_; }

   private:
    std::array<model::JointVector, hal::kArms> q_{}, qd_{}, tau_{};
  };

  static std::size_t idx(int arm) { return static_cast<std::size_t>(arm); }
  void step(double dt_s);
  Eigen::Matrix3d base_rotation() const;
  TablePose leader(double t_s) const;  // the path, before the start-up offsets

  WorldConfig config_;
  ArmPlant& arms_;
  std::array<const canopen::DriveEmulator*, model::kMecanumWheels> wheels_;
  LeaderPath path_;
  std::int64_t start_ns_;  // the path's t = 0
  std::int64_t now_ns_;
  std::int64_t plan_delay_ns_;
  int settle_steps_done_ = 0;
  bool settled_ = false;
  HeldArms held_;
  ArmPlant* plant_;                        // &arms_, or &held_ during a sliced settle
  std::array<double, 4> intent_offset_{};  // added to the plan's x, y, z, yaw
  Eigen::Vector3d human_ff_force_n_ = Eigen::Vector3d::Zero();
  double human_ff_torque_nm_ = 0.0;
  double yaw_inertia_kgm2_ = 1.0;
  std::array<Eigen::Vector3d, hal::kArms> grasp_local_m_;  // table frame
  Eigen::Vector3d hold_local_m_;                            // table frame, human's hold

  PlanarPose base_{};
  model::BaseTwist twist_{};
  TableState table_{};
  std::array<Eigen::Vector3d, hal::kArms> grip_pos_;
  std::array<Eigen::Vector3d, hal::kArms> grip_force_;
  std::array<double, hal::kArms> stretch_{};
  Eigen::Vector3d human_force_ = Eigen::Vector3d::Zero();
  double human_torque_ = 0.0;
  bool human_engaged_ = true;
  Eigen::Vector3d external_force_ = Eigen::Vector3d::Zero();
  std::int64_t external_until_ns_ = 0;
  std::uint64_t steps_ = 0;
};

}  // namespace tandem::sim
