#include "model/baxter_kinematics.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace tandem::model {
namespace {

constexpr double kHalfPi = 1.57079632679;  // the URDF's own rounding of pi/2

struct Origin {
  double x, y, z, roll, pitch, yaw;
};

// URDF joint origins (parent -> child) of the right arm; the left arm shares s0..hand.
constexpr Origin kRightMount{0.024645, -0.219645, 0.118588, 0.0, 0.0, -0.7854};
constexpr Origin kLeftMount{0.024645, 0.219645, 0.118588, 0.0, 0.0, 0.7854};
constexpr std::array<Origin, kArmJoints> kJointOrigins{{
    {0.055695, 0.0, 0.011038, 0.0, 0.0, 0.0},         // s0
    {0.069, 0.0, 0.27035, -kHalfPi, 0.0, 0.0},        // s1
    {0.102, 0.0, 0.0, kHalfPi, 0.0, kHalfPi},         // e0
    {0.069, 0.0, 0.26242, -kHalfPi, -kHalfPi, 0.0},   // e1
    {0.10359, 0.0, 0.0, kHalfPi, 0.0, kHalfPi},       // w0
    {0.01, 0.0, 0.2707, -kHalfPi, -kHalfPi, 0.0},     // w1
    {0.115975, 0.0, 0.0, kHalfPi, 0.0, kHalfPi},      // w2
}};
constexpr double kHandOffsetM = 0.11355;  // w2 -> hand along z

struct Fixed {
  Eigen::Matrix3d rotation;
  Eigen::Vector3d translation_m;
};

// URDF rpy is fixed-axis roll about x, then pitch about y, then yaw about z: R = Rz Ry Rx.
Fixed to_fixed(const Origin& o) {
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(o.yaw, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(o.pitch, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(o.roll, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  return Fixed{r, Eigen::Vector3d(o.x, o.y, o.z)};
}

struct Chain {
  Fixed mount[2];
  std::array<Fixed, kArmJoints> joint;
};

// Built during static initialisation, before any control tick can run.
const Chain kChain = [] {
  Chain c{};
  c.mount[static_cast<int>(Arm::left)] = to_fixed(kLeftMount);
  c.mount[static_cast<int>(Arm::right)] = to_fixed(kRightMount);
  for (int i = 0; i < kArmJoints; ++i) {
    c.joint[static_cast<std::size_t>(i)] = to_fixed(kJointOrigins[static_cast<std::size_t>(i)]);
  }
  return c;
}();

// Walks the chain once; when `jacobian` is non-null also fills the geometric Jacobian of the
// point `tip_offset_m` along the last frame's z; when `frames` is non-null every link's frame.
ArmPose walk(Arm arm, const JointVector& q, double tip_offset_m, Jacobian6x7* jacobian,
             ChainFrames* frames = nullptr) {
  const Fixed& mount = kChain.mount[static_cast<int>(arm)];
  Eigen::Matrix3d r = mount.rotation;
  Eigen::Vector3d p = mount.translation_m;
  std::array<Eigen::Vector3d, kArmJoints> axis;
  std::array<Eigen::Vector3d, kArmJoints> origin;
  for (int i = 0; i < kArmJoints; ++i) {
    const Fixed& f = kChain.joint[static_cast<std::size_t>(i)];
    p += r * f.translation_m;
    r = r * f.rotation;
    // The joint axis is the child frame's z before the joint rotation is applied.
    axis[static_cast<std::size_t>(i)] = r.col(2);
    origin[static_cast<std::size_t>(i)] = p;
    // r * Rz(q): only the x and y columns change.
    const double c = std::cos(q(i));
    const double s = std::sin(q(i));
    const Eigen::Vector3d x = r.col(0);
    r.col(0) = c * x + s * r.col(1);
    r.col(1) = c * r.col(1) - s * x;
    if (frames != nullptr) {
      frames->link[static_cast<std::size_t>(i)].rotation = r;
      frames->link[static_cast<std::size_t>(i)].position_m = p;
    }
  }
  if (frames != nullptr) {
    frames->axis = axis;
    frames->origin = origin;
    frames->hand.rotation = r;
    frames->hand.position_m = p + r.col(2) * kHandOffsetM;
  }
  ArmPose pose;
  pose.rotation = r;
  pose.position_m = p + r.col(2) * (kHandOffsetM + tip_offset_m);
  if (jacobian != nullptr) {
    for (int i = 0; i < kArmJoints; ++i) {
      const Eigen::Vector3d& z = axis[static_cast<std::size_t>(i)];
      jacobian->block<3, 1>(0, i) = z.cross(pose.position_m - origin[static_cast<std::size_t>(i)]);
      jacobian->block<3, 1>(3, i) = z;
    }
  }
  return pose;
}

}  // namespace

const JointLimits& baxter_joint_limits() {
  static const JointLimits limits{
      {-1.70167993878, -2.147, -3.05417993878, -0.05, -3.059, -1.57079632679, -3.059},
      {1.70167993878, 1.047, 3.05417993878, 2.618, 3.059, 2.094, 3.059},
      // Published: 2.5 / 5.0 (baxter.urdf) and 1.5 / 4.0 (Rethink hardware specs): take the lower.
      {1.5, 1.5, 1.5, 1.5, 4.0, 4.0, 4.0},
      // baxter.urdf says 60 / 20 N m; Rethink's spec sheet 50 / 15 N m peak: take the lower.
      {50.0, 50.0, 50.0, 50.0, 15.0, 15.0, 15.0},
  };
  return limits;
}

bool within_position_limits(const JointVector& q, const JointLimits& limits) {
  for (int i = 0; i < kArmJoints; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (!(q(i) >= limits.lower_rad[k] && q(i) <= limits.upper_rad[k])) return false;
  }
  return true;
}

JointVector clamp_to_position_limits(const JointVector& q, const JointLimits& limits) {
  JointVector out;
  for (int i = 0; i < kArmJoints; ++i) {
    const auto k = static_cast<std::size_t>(i);
    out(i) = std::clamp(q(i), limits.lower_rad[k], limits.upper_rad[k]);
  }
  return out;
}

ArmPose hand_pose(Arm arm, const JointVector& q) { return walk(arm, q, 0.0, nullptr); }

ArmPose gripper_pose(Arm arm, const JointVector& q, double gripper_offset_m) {
  return walk(arm, q, gripper_offset_m, nullptr);
}

Jacobian6x7 gripper_jacobian(Arm arm, const JointVector& q, double gripper_offset_m) {
  Jacobian6x7 j;
  walk(arm, q, gripper_offset_m, &j);
  return j;
}

void gripper_pose_and_jacobian(Arm arm, const JointVector& q, double gripper_offset_m,
                               ArmPose& pose, Jacobian6x7& jacobian) {
  pose = walk(arm, q, gripper_offset_m, &jacobian);
}

void chain_frames(Arm arm, const JointVector& q, ChainFrames& out) {
  walk(arm, q, 0.0, nullptr, &out);
}

}  // namespace tandem::model
