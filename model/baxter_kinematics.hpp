#pragma once
// Baxter arm kinematics from the public URDF (baxter_description/urdf/baxter.urdf).
// Frames: the URDF `base` link (the torso sits at the base origin, joint torso_t0 is identity)
// -> <side>_arm_mount -> s0 s1 e0 e1 w0 w1 w2 (each about its local z) -> <side>_hand
// (0.11355 m past w2) -> gripper endpoint (a further offset along the hand's z).
// Everything is fixed-size Eigen and allocation-free so the controller may call it every tick.
#include <array>
#include <cstdint>

#include <Eigen/Core>

namespace tandem::model {

// Same numbering as hal::ArmJoints (0 = left, 1 = right).
enum class Arm : std::uint8_t { left = 0, right = 1 };

inline constexpr int kArmJoints = 7;  // s0 s1 e0 e1 w0 w1 w2

using JointVector = Eigen::Matrix<double, kArmJoints, 1>;
// Rows 0-2: linear velocity of the point [m/s per rad/s]; rows 3-5: angular velocity
// [rad/s per rad/s]; both expressed in the URDF base frame.
using Jacobian6x7 = Eigen::Matrix<double, 6, kArmJoints>;

struct ArmPose {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // columns: frame axes in base frame
};

// Published versions of the electric gripper put the endpoint 0.025 m or 0.05 m past the hand.
inline constexpr double kGripperOffsetShortM = 0.025;
inline constexpr double kGripperOffsetLongM = 0.05;

struct JointLimits {
  std::array<double, kArmJoints> lower_rad;
  std::array<double, kArmJoints> upper_rad;
  std::array<double, kArmJoints> velocity_radps;  // lower of the published values
  std::array<double, kArmJoints> effort_nm;
};

// Identical for both arms (the URDF repeats the numbers per side).
const JointLimits& baxter_joint_limits();

bool within_position_limits(const JointVector& q, const JointLimits& limits);
JointVector clamp_to_position_limits(const JointVector& q, const JointLimits& limits);

// Pose of the URDF <side>_hand link in the URDF base frame.
ArmPose hand_pose(Arm arm, const JointVector& q);
// Pose of the gripper endpoint: hand frame translated by gripper_offset_m along its z.
ArmPose gripper_pose(Arm arm, const JointVector& q, double gripper_offset_m);
// Geometric Jacobian of the gripper endpoint (linear rows first), base frame.
Jacobian6x7 gripper_jacobian(Arm arm, const JointVector& q, double gripper_offset_m);
// Both in one pass over the chain (what the controller and the sim use every tick).
void gripper_pose_and_jacobian(Arm arm, const JointVector& q, double gripper_offset_m,
                               ArmPose& pose, Jacobian6x7& jacobian);

// Every frame of the chain at q, base frame: link i is the child of joint i (upper_shoulder,
// lower_shoulder, upper_elbow, lower_elbow, upper_forearm, lower_forearm, wrist), then the hand;
// axis/origin: joint i's axis and a point on it (what Jacobians and gravity are built from).
struct ChainFrames {
  std::array<ArmPose, kArmJoints> link;
  ArmPose hand;
  std::array<Eigen::Vector3d, kArmJoints> axis;
  std::array<Eigen::Vector3d, kArmJoints> origin;
};
void chain_frames(Arm arm, const JointVector& q, ChainFrames& out);

// Convenience for callers holding std::array joint data (hal::JointArray has this shape).
inline JointVector to_joint_vector(const std::array<double, kArmJoints>& a) {
  return Eigen::Map<const JointVector>(a.data());
}

}  // namespace tandem::model
