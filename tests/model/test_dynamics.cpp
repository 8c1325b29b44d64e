// Gravity of the Baxter arm (model/baxter_dynamics.hpp): the holding torques are the gradient of
// the potential energy, s0 (a vertical axis) carries none, the arm's mass is the URDF's, and a
// payload adds exactly its weight times its lever arm.
#include <gtest/gtest.h>

#include <cmath>

#include "model/baxter_dynamics.hpp"

namespace tandem::model {
namespace {

JointVector pose(int k) {
  JointVector q;
  // A few configurations across the joint ranges (the nominal grasp and others).
  const double table[4][kArmJoints] = {{0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0},
                                       {0.4, 0.3, -1.0, 1.2, 0.8, -0.5, 2.0},
                                       {-1.2, -1.5, 2.5, 0.1, -2.0, 1.9, -1.0},
                                       {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0}};
  for (int i = 0; i < kArmJoints; ++i) q(i) = table[k][i];
  return q;
}

TEST(BaxterGravity, TorqueIsTheGradientOfPotentialEnergy) {
  for (const Arm arm : {Arm::left, Arm::right}) {
    for (int k = 0; k < 4; ++k) {
      const JointVector q = pose(k);
      const JointVector tau = gravity_torque_nm(arm, q, 1.5, kGripperOffsetLongM);
      for (int i = 0; i < kArmJoints; ++i) {
        const double h = 1e-6;
        JointVector a = q, b = q;
        a(i) += h;
        b(i) -= h;
        const double dv = (potential_energy_j(arm, a, 1.5, kGripperOffsetLongM) -
                           potential_energy_j(arm, b, 1.5, kGripperOffsetLongM)) /
                          (2 * h);
        EXPECT_NEAR(tau(i), dv, 1e-6)
            << "arm " << static_cast<int>(arm) << " pose " << k << " joint " << i;
      }
    }
  }
}

TEST(BaxterGravity, VerticalShoulderAxisCarriesNoGravityAndTheArmSags) {
  const JointVector q = pose(0);
  const JointVector tau = gravity_torque_nm(Arm::left, q);
  // s0 turns about the mount's z, which is vertical (the mount has yaw only).
  EXPECT_NEAR(tau(0), 0.0, 1e-9);
  // Arm held out forward: s1 must lift several kg at ~0.4 m, tens of N m, under its 50 N m.
  EXPECT_GT(std::fabs(tau(1)), 10.0);
  EXPECT_LT(std::fabs(tau(1)), baxter_joint_limits().effort_nm[1]);
}

TEST(BaxterGravity, MassIsTheUrdfsAndPayloadAddsItsWeightTimesLever) {
  double mass = 0.0;
  for (const LinkInertial& l : baxter_link_inertials()) mass += l.mass_kg;
  EXPECT_NEAR(mass, 19.71082, 1e-9);  // sum of the URDF's arm links from upper_shoulder to hand
  // Raising the whole arm by lifting everything: V changes by m g dz. Check the payload instead:
  // with q fixed, 2 kg more at the gripper adds 2 g z_gripper to V and 2 g (dz/dq) to tau.
  const JointVector q = pose(1);
  const double v0 = potential_energy_j(Arm::right, q, 0.0, kGripperOffsetShortM);
  const double v2 = potential_energy_j(Arm::right, q, 2.0, kGripperOffsetShortM);
  const ArmPose g = gripper_pose(Arm::right, q, kGripperOffsetShortM);
  EXPECT_NEAR(v2 - v0, 2.0 * kGravityMps2 * g.position_m.z(), 1e-9);
  const Jacobian6x7 j = gripper_jacobian(Arm::right, q, kGripperOffsetShortM);
  const JointVector extra = gravity_torque_nm(Arm::right, q, 2.0, kGripperOffsetShortM) -
                            gravity_torque_nm(Arm::right, q, 0.0, kGripperOffsetShortM);
  for (int i = 0; i < kArmJoints; ++i) EXPECT_NEAR(extra(i), 2.0 * kGravityMps2 * j(2, i), 1e-9);
}

TEST(BaxterGravity, ChainFramesAgreeWithTheHandPose) {
  const JointVector q = pose(2);
  ChainFrames f;
  chain_frames(Arm::left, q, f);
  const ArmPose h = hand_pose(Arm::left, q);
  EXPECT_LT((f.hand.position_m - h.position_m).norm(), 1e-12);
  EXPECT_LT((f.hand.rotation - h.rotation).norm(), 1e-12);
  // The last link (wrist) is the hand's frame shifted back along z by 0.11355 m.
  EXPECT_LT((f.link[6].position_m + f.link[6].rotation.col(2) * 0.11355 - h.position_m).norm(),
            1e-12);
}

}  // namespace
}  // namespace tandem::model
