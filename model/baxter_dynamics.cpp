#include "model/baxter_dynamics.hpp"

#include <Eigen/Geometry>

namespace tandem::model {
namespace {

Eigen::Vector3d world_com(const ArmPose& frame, const LinkInertial& l) {
  return frame.position_m + frame.rotation * Eigen::Vector3d(l.com_m[0], l.com_m[1], l.com_m[2]);
}

}  // namespace

const std::array<LinkInertial, kArmJoints + 1>& baxter_link_inertials() {
  static const std::array<LinkInertial, kArmJoints + 1> links{{
      {"upper_shoulder", 5.70044, {0.01783, 0.00086, 0.19127}},
      {"lower_shoulder", 3.22698, {0.06845, 0.00269, -0.00529}},
      {"upper_elbow", 4.31272, {-0.00276, 0.00132, 0.18086}},
      {"lower_elbow", 2.07206, {0.02611, 0.00159, -0.01117}},
      {"upper_forearm", 2.24665, {-0.00168, 0.0046, 0.13952}},
      {"lower_forearm", 1.60979, {0.06041, 0.00697, 0.006}},
      {"wrist", 0.35093, {0.00198, 0.00125, 0.01855}},
      {"hand", 0.19125, {0.01093, 0.00042, -0.01532}},
  }};
  return links;
}

namespace {

// The bodies gravity acts on, in chain order: the 7 links, the hand, the payload at the grip.
constexpr std::size_t kBodies = kArmJoints + 2;
struct Bodies {
  ChainFrames frames;
  std::array<Eigen::Vector3d, kBodies> com_m;
  std::array<double, kBodies> weight_n{};
};

void bodies(Arm arm, const JointVector& q, double payload_kg, double gripper_offset_m, Bodies& b) {
  chain_frames(arm, q, b.frames);
  const auto& links = baxter_link_inertials();
  for (std::size_t i = 0; i <= kArmJoints; ++i) {
    b.com_m[i] = world_com(i < kArmJoints ? b.frames.link[i] : b.frames.hand, links[i]);
    b.weight_n[i] = links[i].mass_kg * kGravityMps2;
  }
  b.com_m[kArmJoints + 1] =
      b.frames.hand.position_m + b.frames.hand.rotation.col(2) * gripper_offset_m;
  b.weight_n[kArmJoints + 1] = payload_kg * kGravityMps2;
}

}  // namespace

JointVector gravity_torque_nm(Arm arm, const JointVector& q, double payload_kg,
                              double gripper_offset_m) {
  Bodies b;
  bodies(arm, q, payload_kg, gripper_offset_m, b);
  // dV/dq_i = sum over the bodies joint i moves (link i onwards) of weight * dz/dq_i, with
  // dc/dq_i = axis_i x (c - origin_i).
  JointVector tau = JointVector::Zero();
  for (int i = 0; i < kArmJoints; ++i) {
    const auto ji = static_cast<std::size_t>(i);
    for (std::size_t k = ji; k < kBodies; ++k) {
      tau(i) += b.weight_n[k] * b.frames.axis[ji].cross(b.com_m[k] - b.frames.origin[ji]).z();
    }
  }
  return tau;
}

double potential_energy_j(Arm arm, const JointVector& q, double payload_kg,
                          double gripper_offset_m) {
  Bodies b;
  bodies(arm, q, payload_kg, gripper_offset_m, b);
  double v = 0.0;
  for (std::size_t k = 0; k < kBodies; ++k) v += b.weight_n[k] * b.com_m[k].z();
  return v;
}

}  // namespace tandem::model
