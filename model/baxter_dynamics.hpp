#pragma once
// Gravity of a Baxter arm from the public URDF's link inertials (baxter_description/urdf/
// baxter.urdf: mass and centre of mass of upper_shoulder .. wrist and hand; both arms carry the
// same numbers). What a torque-controlled joint (CiA 402 cyclic synchronous torque) adds to the
// impedance law so that the arm floats instead of sagging: the firmware computes it, not the
// drive. Allocation-free, for every tick.
#include <array>

#include "model/baxter_kinematics.hpp"

namespace tandem::model {

inline constexpr double kGravityMps2 = 9.80665;  // standard gravity, along -z of the base frame

struct LinkInertial {
  const char* name;
  double mass_kg;
  std::array<double, 3> com_m;  // in the link's own frame
};
// upper_shoulder, lower_shoulder, upper_elbow, lower_elbow, upper_forearm, lower_forearm,
// wrist, hand (the URDF's inertial blocks; the massless helper links are left out).
const std::array<LinkInertial, kArmJoints + 1>& baxter_link_inertials();

// The joint torques that hold the arm still at q against gravity, N m (the gradient of the
// potential energy below): what gravity compensation adds. `payload_kg` is a point mass at the
// gripper endpoint (gripper_offset_m past the hand), e.g. the arm's share of the table.
JointVector gravity_torque_nm(Arm arm, const JointVector& q, double payload_kg = 0.0,
                              double gripper_offset_m = 0.0);
// Potential energy of the arm (and payload) at q relative to z = 0 of the base frame, J.
double potential_energy_j(Arm arm, const JointVector& q, double payload_kg = 0.0,
                          double gripper_offset_m = 0.0);

}  // namespace tandem::model
