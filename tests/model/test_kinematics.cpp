#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

#include "model/baxter_kinematics.hpp"

namespace tandem::model {
namespace {

// Portable uniform in [lo, hi): std:: distributions differ between standard libraries.
double uniform(std::mt19937_64& rng, double lo, double hi) {
  const double u = static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0);
  return lo + (hi - lo) * u;
}

JointVector random_q(std::mt19937_64& rng) {
  const JointLimits& lim = baxter_joint_limits();
  JointVector q;
  for (int i = 0; i < kArmJoints; ++i) {
    q(i) = uniform(rng, lim.lower_rad[static_cast<std::size_t>(i)],
                   lim.upper_rad[static_cast<std::size_t>(i)]);
  }
  return q;
}

// Zero pose worked through by hand in the arm-mount frame. With A = Rz(pi/2) Rx(pi/2) (maps
// x->y, y->z, z->x) and B = Ry(-pi/2) Rx(-pi/2) = A^T, every joint frame's z alternates between
// mount +y (s1, e1, w1) and mount +x (e0, w0, w2); summing the origins along those axes gives
//   x = 0.055695 + 0.069 + 0.102 + 0.26242 + 0.10359 + 0.2707 + 0.115975 + 0.11355 = 1.09293
//   z = 0.011038 + 0.27035 - 0.069 - 0.01 = 0.202388,  y = 0
// and the hand frame axes are (x, y, z)_hand = (-z, +y, +x)_mount.
TEST(BaxterKinematics, ZeroPoseMatchesHandComputedChain) {
  const double reach = 1.09293;
  const double height = 0.202388;
  for (Arm arm : {Arm::left, Arm::right}) {
    const double yaw = arm == Arm::left ? 0.7854 : -0.7854;
    const double mount_y = arm == Arm::left ? 0.219645 : -0.219645;
    const ArmPose pose = hand_pose(arm, JointVector::Zero());
    EXPECT_NEAR(pose.position_m.x(), 0.024645 + reach * std::cos(yaw), 1e-9);
    EXPECT_NEAR(pose.position_m.y(), mount_y + reach * std::sin(yaw), 1e-9);
    EXPECT_NEAR(pose.position_m.z(), 0.118588 + height, 1e-9);
    Eigen::Matrix3d mount_axes;  // hand axes in the mount frame, as columns
    mount_axes << 0, 0, 1, 0, 1, 0, -1, 0, 0;
    const Eigen::Matrix3d expected =
        Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * mount_axes;
    EXPECT_LT((pose.rotation - expected).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(BaxterKinematics, GripperOffsetIsAlongHandZ) {
  std::mt19937_64 rng(7);
  for (int n = 0; n < 20; ++n) {
    const JointVector q = random_q(rng);
    const ArmPose hand = hand_pose(Arm::right, q);
    const ArmPose grip = gripper_pose(Arm::right, q, kGripperOffsetLongM);
    const Eigen::Vector3d d = grip.position_m - hand.position_m;
    EXPECT_NEAR(d.norm(), kGripperOffsetLongM, 1e-12);
    EXPECT_NEAR(d.normalized().dot(hand.rotation.col(2)), 1.0, 1e-12);
    EXPECT_LT((grip.rotation - hand.rotation).cwiseAbs().maxCoeff(), 1e-15);
  }
}

TEST(BaxterKinematics, RotationIsOrthonormal) {
  std::mt19937_64 rng(11);
  for (int n = 0; n < 50; ++n) {
    const ArmPose p = hand_pose(Arm::left, random_q(rng));
    EXPECT_LT((p.rotation * p.rotation.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
    EXPECT_NEAR(p.rotation.determinant(), 1.0, 1e-12);
  }
}

TEST(BaxterKinematics, JacobianMatchesFiniteDifferences) {
  std::mt19937_64 rng(42);
  const double h = 1e-6;
  for (Arm arm : {Arm::left, Arm::right}) {
    for (int n = 0; n < 30; ++n) {
      const JointVector q = random_q(rng);
      ArmPose pose;
      Jacobian6x7 j;
      gripper_pose_and_jacobian(arm, q, kGripperOffsetShortM, pose, j);
      EXPECT_LT((j - gripper_jacobian(arm, q, kGripperOffsetShortM)).norm(), 1e-15);
      for (int i = 0; i < kArmJoints; ++i) {
        JointVector qp = q, qm = q;
        qp(i) += h;
        qm(i) -= h;
        const ArmPose pp = gripper_pose(arm, qp, kGripperOffsetShortM);
        const ArmPose pm = gripper_pose(arm, qm, kGripperOffsetShortM);
        const Eigen::Vector3d v = (pp.position_m - pm.position_m) / (2.0 * h);
        // Angular velocity from dR R^T = [w]x.
        const Eigen::Matrix3d w_hat =
            (pp.rotation - pm.rotation) / (2.0 * h) * pose.rotation.transpose();
        const Eigen::Vector3d w(w_hat(2, 1), w_hat(0, 2), w_hat(1, 0));
        EXPECT_LT((j.block<3, 1>(0, i) - v).norm(), 1e-7) << "joint " << i;
        EXPECT_LT((j.block<3, 1>(3, i) - w).norm(), 1e-7) << "joint " << i;
      }
    }
  }
}

// Reflecting the robot in its x-z plane maps the right arm onto the left: the joints whose axes
// lie in that plane at zero pose (s0, e0, w0, w2) change sign, the others (s1, e1, w1) do not.
TEST(BaxterKinematics, LeftIsMirrorOfRight) {
  std::mt19937_64 rng(3);
  const Eigen::Matrix3d s = Eigen::Vector3d(1.0, -1.0, 1.0).asDiagonal();
  const JointVector flip = (JointVector() << -1, 1, -1, 1, -1, 1, -1).finished();
  // 1e-10, not 1e-15: the URDF writes pi/2 as 1.57079632679, so the mirror is not exact.
  for (int n = 0; n < 50; ++n) {
    const JointVector q = random_q(rng);
    const ArmPose right = hand_pose(Arm::right, q);
    const ArmPose left = hand_pose(Arm::left, flip.cwiseProduct(q));
    EXPECT_LT((left.position_m - s * right.position_m).norm(), 1e-10);
    // A reflected frame is improper; compare axes up to the reflection of each axis.
    EXPECT_LT((left.rotation - s * right.rotation * s).cwiseAbs().maxCoeff(), 1e-10);
  }
}

TEST(BaxterKinematics, JointLimits) {
  const JointLimits& lim = baxter_joint_limits();
  for (int i = 0; i < kArmJoints; ++i) {
    const auto k = static_cast<std::size_t>(i);
    EXPECT_LT(lim.lower_rad[k], lim.upper_rad[k]);
    EXPECT_GT(lim.velocity_radps[k], 0.0);
  }
  EXPECT_DOUBLE_EQ(lim.upper_rad[1], 1.047);
  EXPECT_DOUBLE_EQ(lim.lower_rad[3], -0.05);
  EXPECT_DOUBLE_EQ(lim.velocity_radps[0], 1.5);
  EXPECT_DOUBLE_EQ(lim.velocity_radps[6], 4.0);
  EXPECT_TRUE(within_position_limits(JointVector::Zero(), lim));
  JointVector q = JointVector::Zero();
  q(3) = -0.1;  // e1 below -0.05
  EXPECT_FALSE(within_position_limits(q, lim));
  EXPECT_DOUBLE_EQ(clamp_to_position_limits(q, lim)(3), -0.05);
  q(3) = std::nan("");
  EXPECT_FALSE(within_position_limits(q, lim));
}

TEST(BaxterKinematics, ToJointVectorKeepsOrder) {
  const std::array<double, kArmJoints> a{1, 2, 3, 4, 5, 6, 7};
  const JointVector v = to_joint_vector(a);
  for (int i = 0; i < kArmJoints; ++i) EXPECT_EQ(v(i), a[static_cast<std::size_t>(i)]);
}

// `tandem-lab fk` from the outside: the binary sits in <build>/bin, this test in <build>/tests/bin.
std::string lab_binary() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (n <= 0) return {};
  std::string self(buf, static_cast<std::size_t>(n));
  for (int up = 0; up < 3; ++up) self = self.substr(0, self.rfind('/'));
  return self + "/bin/tandem-lab";
}

struct RunResult {
  int exit_code = -1;
  std::string out;
};

RunResult run(const std::string& args) {
  RunResult r;
  // A cross build runs its tests under qemu-user; the child binary needs the emulator too.
  const char* emulator = std::getenv("TANDEM_TEST_EMULATOR");
  const std::string prefix = emulator != nullptr && *emulator != 0 ? std::string(emulator) + " " : "";
  FILE* f = popen((prefix + lab_binary() + " " + args + " 2>/dev/null").c_str(), "r");
  if (f == nullptr) return r;
  char buf[512];
  while (std::fgets(buf, sizeof(buf), f) != nullptr) r.out += buf;
  const int status = pclose(f);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

TEST(LabFk, PrintsHandPoseAsJson) {
  ASSERT_EQ(access(lab_binary().c_str(), X_OK), 0)
      << lab_binary() << " not found: build the tandem-lab target first";
  const JointVector q = (JointVector() << 0.3, -0.5, 1.1, 1.2, -0.4, 0.9, 2.0).finished();
  for (Arm arm : {Arm::left, Arm::right}) {
    const RunResult r = run(std::string("fk --arm ") + (arm == Arm::left ? "left" : "right") +
                            " 0.3 -0.5 1.1 1.2 -0.4 0.9 2.0");
    ASSERT_EQ(r.exit_code, 0);
    double v[12];
    const int got = std::sscanf(
        r.out.c_str(),
        "{\"position_m\": [%lf, %lf, %lf], \"rotation\": [[%lf, %lf, %lf], [%lf, %lf, %lf], "
        "[%lf, %lf, %lf]]}",
        &v[0], &v[1], &v[2], &v[3], &v[4], &v[5], &v[6], &v[7], &v[8], &v[9], &v[10], &v[11]);
    ASSERT_EQ(got, 12) << r.out;
    const ArmPose p = hand_pose(arm, q);
    // Not bit-exact: the binary and this test may be compiled with different FMA contraction.
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(v[i], p.position_m(i), 1e-12);
    for (int i = 0; i < 9; ++i) EXPECT_NEAR(v[3 + i], p.rotation(i / 3, i % 3), 1e-12);
  }
}

TEST(LabFk, BadArgumentsExitTwo) {
  ASSERT_EQ(access(lab_binary().c_str(), X_OK), 0) << lab_binary() << " not found";
  EXPECT_EQ(run("fk --arm middle 0 0 0 0 0 0 0").exit_code, 2);
  EXPECT_EQ(run("fk --arm left 0 0 0").exit_code, 2);
  EXPECT_EQ(run("fk --arm left 0 0 0 0 0 0 0 0").exit_code, 2);
  EXPECT_EQ(run("fk --arm left 0 0 0 zero 0 0 0").exit_code, 2);
  EXPECT_EQ(run("fk --arm left 0 0 0 nan 0 0 0").exit_code, 2);
  EXPECT_EQ(run("fk 0 0 0 0 0 0 0").exit_code, 2);
  EXPECT_EQ(run("fk --arm left 0 0 0 0 0 0 0").exit_code, 0);
}

}  // namespace
}  // namespace tandem::model
