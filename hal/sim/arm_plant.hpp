#pragma once
// The two arms as the simulated world sees them (hal/sim/sim_world.hpp): joint angles and
// rates to place the grippers, and the external joint torques the table puts on them. Two
// implementations: SimArms (the arms inside the lockstep simulator, integrated by the world's
// substeps) and JointDriveSim (the arms as 14 emulated CiA 402 joint drives on CAN, which
// integrate themselves as time passes; there step() only sets the torque for the coming
// interval). So the same world, table and human leader run on either side of the CAN bus.
#include <array>

#include "hal/arm_joints.hpp"
#include "model/baxter_kinematics.hpp"

namespace tandem::sim {

class ArmPlant {
 public:
  virtual ~ArmPlant() = default;
  // URDF angles and rates of arm 0 (left) or 1 (right), as of the last step.
  virtual const model::JointVector& position_rad(int arm) const = 0;
  virtual const model::JointVector& velocity_radps(int arm) const = 0;
  // The world's torques on the joints (URDF frame) over the next dt_s.
  virtual void step(double dt_s,
                    const std::array<model::JointVector, hal::kArms>& external_torque_nm) = 0;
};

}  // namespace tandem::sim
