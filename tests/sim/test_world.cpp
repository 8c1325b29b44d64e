// The simulated world: geometry, settling, determinism, base odometry through the real CANopen
// path, and the table staying in the grippers while an ideal follower moves the base.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include "hal/canopen/master.hpp"
#include "hal/sim/sim_robot.hpp"
#include "model/baxter_kinematics.hpp"
#include "model/mecanum.hpp"

namespace tandem::sim {
namespace {

constexpr std::int64_t kTickNs = 5'000'000;

TrialPlan still_plan() {
  TrialPlan p;
  p.start = {0.5, -0.3, 0.75, 0.2};
  p.duration_s = 30.0;
  p.style.tremor_m = 0.0;
  return p;
}

// Robot + CANopen master + a controller that holds the arms at the nominal pose and drives
// the base with a twist chosen by the test.
struct Rig {
  std::unique_ptr<SimRobot> robot;
  std::unique_ptr<canopen::CanopenWheelBase> base;
  hal::WheelBaseState wheels{};
  std::int64_t t_ns = 0;

  explicit Rig(std::unique_ptr<SimRobot> r) : robot(std::move(r)) {
    base = std::make_unique<canopen::CanopenWheelBase>(robot->controller_bus(), robot->clock());
    std::string err;
    EXPECT_TRUE(base->start(err)) << err;
    t_ns = robot->clock().now_ns();
  }

  void tick(const model::BaseTwist& twist) {
    t_ns += kTickNs;
    robot->clock().sleep_until_ns(t_ns);
    base->read(wheels);
    hal::WheelCommand cmd;
    cmd.request = hal::DriveRequest::enable;
    const model::WheelSpeeds w =
        model::mecanum_inverse(robot->world().config().geometry.base, twist);
    for (std::size_t i = 0; i < w.size(); ++i) cmd.velocity_radps[i] = w[i];
    base->write(cmd);
    for (int a = 0; a < hal::kArms; ++a) {
      hal::JointCommand jc;
      const model::JointVector q = nominal_arm_configuration(static_cast<model::Arm>(a));
      for (int j = 0; j < hal::kJointsPerArm; ++j) {
        const auto k = static_cast<std::size_t>(j);
        jc.position_rad[k] = q(j);
        jc.stiffness_nm_per_rad[k] = j < 4 ? 120.0 : 30.0;
        jc.damping_nms_per_rad[k] = j < 4 ? 12.0 : 2.0;
      }
      robot->arms().write(a, jc);
    }
  }
};

// Follows the human's intent perfectly in velocity, with a little position feedback so the
// drives' lag does not accumulate: the ideal follower the real controller is compared with.
struct IdealFollower {
  double yaw_offset = 0;   // table yaw - base yaw at the start
  Eigen::Vector2d centre_b; // table centre in the base frame at the start

  explicit IdealFollower(const SimWorld& w) {
    yaw_offset = w.table().yaw_rad - w.base_pose().yaw_rad;
    const Eigen::Vector2d d(w.table().position_m.x() - w.base_pose().x_m,
                            w.table().position_m.y() - w.base_pose().y_m);
    centre_b = Eigen::Rotation2Dd(-w.base_pose().yaw_rad) * d;
  }

  model::BaseTwist twist(const SimWorld& w) const {
    const TablePose in = w.human_intent();
    const double yaw_d = in.yaw_rad - yaw_offset;
    const Eigen::Vector2d r = Eigen::Rotation2Dd(yaw_d) * centre_b;
    const Eigen::Vector2d p_d = Eigen::Vector2d(in.x_m, in.y_m) - r;
    // Velocity of the base point when the table-base pair moves rigidly with the intent.
    const Eigen::Vector2d v_d =
        Eigen::Vector2d(in.vx_mps, in.vy_mps) - in.yaw_rate_rps * Eigen::Vector2d(-r.y(), r.x());
    const PlanarPose& b = w.base_pose();
    const double gain = 2.0;
    const Eigen::Vector2d v = v_d + gain * (p_d - Eigen::Vector2d(b.x_m, b.y_m));
    const Eigen::Vector2d v_b = Eigen::Rotation2Dd(-b.yaw_rad) * v;
    return {v_b.x(), v_b.y(), in.yaw_rate_rps + gain * (yaw_d - b.yaw_rad)};
  }
};

TEST(World, NominalConfigurationHoldsTheNearEdge) {
  const model::JointLimits& lim = model::baxter_joint_limits();
  for (model::Arm arm : {model::Arm::left, model::Arm::right}) {
    const model::JointVector q = nominal_arm_configuration(arm);
    EXPECT_TRUE(model::within_position_limits(q, lim));
    for (int j = 0; j < model::kArmJoints; ++j) {
      const auto k = static_cast<std::size_t>(j);
      EXPECT_GT(std::min(q(j) - lim.lower_rad[k], lim.upper_rad[k] - q(j)), 0.3) << j;
    }
    const model::ArmPose p = model::gripper_pose(arm, q, model::kGripperOffsetShortM);
    const double side = arm == model::Arm::left ? 1.0 : -1.0;
    EXPECT_LT((p.position_m - Eigen::Vector3d(0.75, side * 0.25, -0.05)).norm(), 1e-4);
    EXPECT_GT(-p.rotation.col(2).z(), 0.999);  // pointing down
    // Well-conditioned: far from a singularity.
    const model::Jacobian6x7 j = model::gripper_jacobian(arm, q, model::kGripperOffsetShortM);
    // Translational manipulability sqrt(det(Jv Jv^T)) (closed-form 3x3 determinant; Eigen's
    // decompositions trip GCC 12 false warnings under -march=native with AVX-512).
    const Eigen::Matrix3d jjt = j.topRows<3>() * j.topRows<3>().transpose();
    EXPECT_GT(std::sqrt(jjt.determinant()), 0.05);
  }
}

TEST(World, StartsAtRestHoldingTheTable) {
  SimRobot robot(SimRobotConfig{}, 1, still_plan());
  const SimWorld& w = robot.world();
  // Placed at the plan's start, then settled a little under the table's weight.
  EXPECT_NEAR(w.table().position_m.x(), 0.5, 0.03);
  EXPECT_NEAR(w.table().position_m.y(), -0.3, 0.03);
  EXPECT_NEAR(w.table().yaw_rad, 0.2, 0.01);
  EXPECT_LT(w.table().velocity_mps.norm(), 1e-3);
  // The human's intent starts exactly at the settled table.
  const TablePose in = w.human_intent();
  EXPECT_NEAR(in.x_m, w.table().position_m.x(), 1e-9);
  EXPECT_NEAR(in.z_m, w.table().position_m.z(), 1e-9);
  EXPECT_NEAR(in.yaw_rad, w.table().yaw_rad, 1e-9);
  // The near edge is in front of the base, the table centre about 0.75 + 0.6 - 0.03 m ahead.
  const Eigen::Vector2d d(w.table().position_m.x() - w.base_pose().x_m,
                          w.table().position_m.y() - w.base_pose().y_m);
  EXPECT_NEAR(d.norm(), 1.32, 0.03);
  const Eigen::Vector3d p0 = w.table().position_m;
  robot.clock().sleep_until_ns(2'000'000'000);
  EXPECT_LT((w.table().position_m - p0).norm(), 1e-3);  // no start-up transient
  double grip_z = 0.0;
  for (int a = 0; a < hal::kArms; ++a) {
    EXPECT_LT(w.grasp_stretch_m(a), 5e-3);
    EXPECT_LT(w.interaction_force_n(a).z(), -5.0);  // each arm carries part of the weight
    grip_z -= w.interaction_force_n(a).z();
  }
  EXPECT_GT(w.human_force_n().z(), 0.5 * 10.0 * 9.81 - 1.0);  // at least the human's share
  EXPECT_NEAR(grip_z + w.human_force_n().z(), 10.0 * 9.81, 0.2);  // the weight is carried
}

// Arms that do not integrate (as tandem-drive-sim's joint drives, which move with their own
// time): step() keeps the last torques.
struct StaticArms final : ArmPlant {
  std::array<model::JointVector, hal::kArms> q{}, qd{}, tau{};
  int steps = 0;
  StaticArms() {
    for (int a = 0; a < hal::kArms; ++a) {
      q[static_cast<std::size_t>(a)] = nominal_arm_configuration(static_cast<model::Arm>(a));
      qd[static_cast<std::size_t>(a)].setZero();
    }
  }
  const model::JointVector& position_rad(int a) const override {
    return q[static_cast<std::size_t>(a)];
  }
  const model::JointVector& velocity_radps(int a) const override {
    return qd[static_cast<std::size_t>(a)];
  }
  void step(double, const std::array<model::JointVector, hal::kArms>& t) override {
    tau = t;
    ++steps;
  }
};

// The drive side settles in slices between serving its buses; on arms that do not move it is
// the settle of the constructor, bit for bit, and the arms get the settled table's torques
// once, at the end (not 4000 times while it settles).
TEST(World, SettlingInSlicesEqualsSettlingAtOnce) {
  constexpr std::array<const canopen::DriveEmulator*, model::kMecanumWheels> no_wheels{};
  StaticArms a_once, a_sliced;
  SimWorld once(WorldConfig{}, a_once, no_wheels, still_plan(), 0, 1'000'000'000);
  SimWorld sliced(WorldConfig{}, a_sliced, no_wheels, still_plan(), 0, 1'000'000'000,
                  SimWorld::Settle::in_slices);
  EXPECT_TRUE(once.settled());
  EXPECT_FALSE(sliced.settled());
  int calls = 1;
  while (!sliced.settle_some(7)) ++calls;
  EXPECT_EQ(calls, (4000 + 6) / 7);    // 2 s at 0.5 ms
  EXPECT_TRUE(sliced.settle_some(7));  // stays settled, no more steps
  EXPECT_EQ(a_sliced.steps, 1);
  EXPECT_EQ(a_once.steps, 4000);
  for (int a = 0; a < hal::kArms; ++a) {
    const auto k = static_cast<std::size_t>(a);
    EXPECT_TRUE(a_sliced.tau[k] == a_once.tau[k]) << a;
    EXPECT_GT(a_sliced.tau[k].norm(), 1.0) << a;  // the table's weight on the joints
  }
  sliced.restart_clock(0);
  StateHash h_once, h_sliced;
  once.hash_into(h_once);
  sliced.hash_into(h_sliced);
  EXPECT_EQ(h_once.value(), h_sliced.value());
  EXPECT_EQ(sliced.table().position_m, once.table().position_m);
  EXPECT_EQ(sliced.human_force_n(), once.human_force_n());
  // The clock restarts where the caller finished settling; the plan's delay follows it.
  sliced.restart_clock(3'000'000'000);
  EXPECT_DOUBLE_EQ(sliced.elapsed_s(), -1.0);
}

TEST(World, SameSeedSameHashDifferentSeedDifferentHash) {
  auto run = [](std::uint64_t seed) {
    Rig rig(std::make_unique<SimRobot>(SimRobotConfig{}, seed, Task::lateral_left));
    const IdealFollower f(rig.robot->world());
    std::uint64_t mid = 0;
    for (int i = 0; i < 800; ++i) {
      rig.tick(f.twist(rig.robot->world()));
      if (i == 400) mid = rig.robot->state_hash();
    }
    EXPECT_NE(mid, rig.robot->state_hash());
    return rig.robot->state_hash();
  };
  const std::uint64_t a = run(7);
  EXPECT_EQ(a, run(7));
  EXPECT_NE(a, run(8));
}

TEST(World, OpenLoopBaseMovesAsMecanumFkPredicts) {
  Rig rig(std::make_unique<SimRobot>(SimRobotConfig{}, 3, still_plan()));
  SimWorld& w = rig.robot->world();
  w.set_human_engaged(false);  // the base moves alone; the table just hangs in the grippers
  const model::MecanumGeometry& g = w.config().geometry.base;
  const PlanarPose start = w.base_pose();
  PlanarPose odo = start;  // integrated from what the CANopen master reports
  const model::BaseTwist cmd{0.25, -0.15, 0.3};
  const double seconds = 3.0;
  const int ticks = static_cast<int>(seconds / 0.005);
  for (int i = 0; i < ticks; ++i) {
    rig.tick(cmd);
    const model::BaseTwist m = model::mecanum_forward(g, rig.wheels.velocity_radps);
    const double yaw_mid = odo.yaw_rad + 0.5 * m.wz_radps * 0.005;
    odo.x_m += (std::cos(yaw_mid) * m.vx_mps - std::sin(yaw_mid) * m.vy_mps) * 0.005;
    odo.y_m += (std::sin(yaw_mid) * m.vx_mps + std::cos(yaw_mid) * m.vy_mps) * 0.005;
    odo.yaw_rad += m.wz_radps * 0.005;
  }
  // The drives reached the commanded speed.
  const model::BaseTwist now = w.base_twist();
  EXPECT_NEAR(now.vx_mps, cmd.vx_mps, 0.01);
  EXPECT_NEAR(now.vy_mps, cmd.vy_mps, 0.01);
  EXPECT_NEAR(now.wz_radps, cmd.wz_radps, 0.01);
  // Ground truth and odometry from the drives' reported velocities agree (5 ms sampling).
  const PlanarPose& b = w.base_pose();
  EXPECT_NEAR(b.x_m, odo.x_m, 0.01);
  EXPECT_NEAR(b.y_m, odo.y_m, 0.01);
  EXPECT_NEAR(b.yaw_rad, odo.yaw_rad, 0.01);
  // And both match the commanded twist, integrated, less the drives' start-up lag.
  EXPECT_NEAR(b.yaw_rad - start.yaw_rad, cmd.wz_radps * seconds, 0.05 * cmd.wz_radps * seconds);
  EXPECT_LT(w.grasp_stretch_m(0), 0.01);
  EXPECT_LT(w.grasp_stretch_m(1), 0.01);
}

TEST(World, HumanPullMovesTheGrippersWhenTheBaseStandsStill) {
  SimRobot robot(SimRobotConfig{}, 5, still_plan());
  SimWorld& w = robot.world();
  robot.clock().sleep_until_ns(10'000'000);
  const Eigen::Vector3d g_before = w.gripper_position_m(0);
  // Pull along the table's axis, away from the robot.
  const Eigen::Vector3d dir(std::cos(0.2), std::sin(0.2), 0.0);
  w.set_external_force(40.0 * dir, 2'000'000'000);
  robot.clock().sleep_until_ns(1'500'000'000);
  const Eigen::Vector3d moved = w.gripper_position_m(0) - g_before;
  EXPECT_GT(moved.dot(dir), 0.01);
  EXPECT_GT(w.interaction_force_n(0).dot(dir), 5.0);
  hal::JointState s;
  ASSERT_EQ(robot.arms().read(0, s), hal::Status::ok);
  double effort = 0;
  for (double e : s.effort_nm) effort += std::abs(e);
  EXPECT_GT(effort, 1.0);
}

TEST(World, TableStaysHeldWhenTheBaseFollows) {
  for (Task task : {Task::forward, Task::lateral_left, Task::rotate_ccw, Task::lift_forward}) {
    Rig rig(std::make_unique<SimRobot>(SimRobotConfig{}, 11, task));
    SimWorld& w = rig.robot->world();
    const IdealFollower f(w);
    double max_stretch = 0.0, max_err = 0.0, max_speed = 0.0;
    const int ticks = static_cast<int>(w.plan().duration_s / 0.005);
    for (int i = 0; i < ticks; ++i) {
      rig.tick(f.twist(w));
      max_stretch = std::max({max_stretch, w.grasp_stretch_m(0), w.grasp_stretch_m(1)});
      const TablePose in = w.human_intent();
      // Horizontal only: this follower moves the base, not the arms, so lifts are not followed.
      max_err = std::max(max_err, (w.table().position_m.head<2>() - Eigen::Vector2d(in.x_m, in.y_m)).norm());
      max_speed = std::max(max_speed, w.table().velocity_mps.head<2>().norm());
    }
    EXPECT_LT(max_stretch, 0.01) << task_name(task);
    EXPECT_LT(max_err, 0.15) << task_name(task);
    EXPECT_GT(max_speed, 0.05) << task_name(task);  // the table did move
    std::printf("%-14s stretch %.4f m  intent error %.3f m  peak speed %.2f m/s\n",
                std::string(task_name(task)).c_str(), max_stretch, max_err, max_speed);
  }
}

TEST(World, TableStaysInTheGrippersWhenTheHumanLetsGo) {
  SimRobot robot(SimRobotConfig{}, 9, still_plan());
  SimWorld& w = robot.world();
  const double z0 = w.table().position_m.z();
  w.set_human_engaged(false);
  robot.clock().sleep_until_ns(6'000'000'000);
  EXPECT_TRUE(w.table().position_m.allFinite());
  EXPECT_LT(w.table().position_m.z(), z0 - 0.005);  // it sags: the arms alone carry it
  EXPECT_GT(w.table().position_m.z(), z0 - 0.5);
  EXPECT_LT(w.grasp_stretch_m(0), 0.02);
  EXPECT_LT(w.table().velocity_mps.norm(), 0.03);  // and comes to rest (soft hold gains swing)
}

TEST(World, ConfigValidation) {
  EXPECT_EQ(validate(SimRobotConfig{}), nullptr);
  SimRobotConfig c;
  c.world.table.mass_kg = -1;
  EXPECT_NE(validate(c), nullptr);
  c = SimRobotConfig{};
  c.physics_step_ns = 0;
  EXPECT_NE(validate(c), nullptr);
  c = SimRobotConfig{};
  c.world.human.weight_share = 1.5;
  EXPECT_NE(validate(c), nullptr);
}

}  // namespace
}  // namespace tandem::sim
