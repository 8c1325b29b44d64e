#pragma once
// Two simulated Baxter arms behind hal::ArmJoints.
//
// Model per joint (joint space, diagonal inertia; the arm's own gravity is assumed perfectly
// compensated by the robot, as Baxter's controller does, so it does not appear):
//   q_ref' = (q_set - q_ref) / setpoint_time_constant_s     (first-order set-point response)
//   tau_imp = clamp(K (q_ref - q) - D qdot, +-effort limit)  (the commanded impedance)
//   I qddot = tau_imp + tau_ext - b qdot                     (inertia, viscous friction)
// with qdot saturated at the joint velocity limit and hard stops at the position limits.
// tau_ext is what the world applies (the table's pull, J^T F). The reported effort is tau_imp,
// the torque the impedance produces: the interaction-force proxy a real arm's effort gives.
// Until the first write() an arm holds its initial position with hold_stiffness/hold_damping.
//
// Faults (per arm): NaN in one joint's position reading, stale (the reading freezes, stamp
// included, and read() says Status::stale), failed read (Status::failed, output untouched).
#include <array>
#include <cstdint>

#include "hal/arm_joints.hpp"
#include "hal/clock.hpp"
#include "hal/sim/arm_plant.hpp"
#include "hal/sim/state_hash.hpp"
#include "model/baxter_kinematics.hpp"

namespace tandem::sim {

struct SimArmsConfig {
  // Rough effective inertias of the Baxter links about each joint [kg m^2].
  hal::JointArray inertia_kgm2{1.2, 1.2, 0.35, 0.35, 0.06, 0.06, 0.02};
  hal::JointArray viscous_nms_per_rad{0.7, 0.7, 0.7, 0.7, 0.7, 0.7, 0.7};  // URDF <dynamics>
  double setpoint_time_constant_s = 0.01;
  hal::JointArray hold_stiffness_nm_per_rad{100, 100, 60, 60, 20, 20, 10};
  hal::JointArray hold_damping_nms_per_rad{10, 10, 5, 5, 1.5, 1.5, 0.8};
};

// Returns nullptr when usable, else "field: expected ..." (a string literal).
const char* validate(const SimArmsConfig& config);

class SimArms final : public hal::ArmJoints, public ArmPlant {
 public:
  SimArms(const hal::Clock& clock, const SimArmsConfig& config,
          const std::array<model::JointVector, hal::kArms>& initial_q);

  hal::Status read(int arm, hal::JointState& out) override;
  hal::Status write(int arm, const hal::JointCommand& cmd) override;

  // Physics, called by the world once per substep with the external joint torques.
  void step(double dt_s,
            const std::array<model::JointVector, hal::kArms>& external_torque_nm) override;

  // Ground truth.
  const model::JointVector& position_rad(int arm) const override { return arm_[idx(arm)].q; }
  const model::JointVector& velocity_radps(int arm) const override { return arm_[idx(arm)].qd; }
  const model::JointVector& effort_nm(int arm) const { return arm_[idx(arm)].tau_imp; }
  const model::JointVector& reference_rad(int arm) const { return arm_[idx(arm)].q_ref; }
  std::uint64_t writes(int arm) const { return arm_[idx(arm)].writes; }

  // Fault injection. joint < 0 clears the NaN fault.
  void set_nan_fault(int arm, int joint) { arm_[idx(arm)].nan_joint = joint; }
  void set_stale_fault(int arm, bool on);
  void set_read_failure(int arm, bool on) { arm_[idx(arm)].read_fails = on; }
  // The joint's encoder stops: its position reads what it was now and its velocity 0 (both
  // come from that encoder), while the reading stays fresh and the arm moves on. joint < 0 clears.
  void set_frozen_encoder(int arm, int joint);
  void clear_faults();

  void hash_into(StateHash& h) const;

 private:
  struct ArmState {
    model::JointVector q, qd, q_ref, q_set, stiffness, damping, tau_imp;
    std::uint64_t writes = 0;
    int nan_joint = -1;
    bool read_fails = false;
    bool stale = false;
    hal::JointState frozen{};
    int frozen_joint = -1;
    double frozen_position_rad = 0;
  };
  static std::size_t idx(int arm) { return static_cast<std::size_t>(arm); }
  void fill(const ArmState& a, hal::JointState& out) const;

  const hal::Clock& clock_;
  SimArmsConfig config_;
  std::array<ArmState, hal::kArms> arm_;
};

}  // namespace tandem::sim
