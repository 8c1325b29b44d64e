#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <string>

#include "control/arm_lift.hpp"
#include "control/controller.hpp"
#include "control/safety_monitor.hpp"
#include "control/safety_rig.hpp"
#include "model/baxter_kinematics.hpp"

namespace tandem::ctrl {
namespace {

constexpr double kDt = 0.005;
const double kNaN = std::numeric_limits<double>::quiet_NaN();

// The carry pose of the simulation (hal/sim/sim_world.cpp kNominalRight; the left arm mirrored).
const hal::JointArray kRight{0.730791510,  -0.397686072, 0.114064655, 1.197479480,
                             -0.149915767, 0.778964158,  0.096810198};
hal::JointArray left_of(const hal::JointArray& r) {
  hal::JointArray l = r;
  for (int j : {0, 2, 4, 6}) l[static_cast<std::size_t>(j)] = -l[static_cast<std::size_t>(j)];
  return l;
}

ArmLiftConfig enabled_config() {
  ArmLiftConfig c;
  c.enabled = true;
  c.gain = 0.0;
  c.carried_force_n = 10.0;
  c.force_time_s = 0.1;
  c.deflection_band_m = 0.05;
  c.max_lift_m = 0.3;
  return c;
}

// A held table: both arms valid with the carry pose as reference, `force_z_n` upward in total.
StateEstimate held(double force_z_n, double rise_m = 0.0) {
  StateEstimate e;
  e.arms_valid = e.reference_set = e.forces_valid = true;
  e.reference_q_rad = {left_of(kRight), kRight};
  e.gripper_force_n[0] = {0.0, 0.0, 0.5 * force_z_n};
  e.gripper_force_n[1] = {0.0, 0.0, 0.5 * force_z_n};
  e.mean_displacement_m = {0.0, 0.0, rise_m};
  return e;
}

model::ArmPose pose_of(std::size_t arm, const hal::JointArray& q) {
  return model::gripper_pose(static_cast<model::Arm>(arm), model::to_joint_vector(q), 0.025);
}

// The deflection that carries F_carried on the start pose's stiffness: where the band is centred.
double carry_m(const ArmLift& lift) {
  return lift.config().carried_force_n / lift.stiffness_z_n_per_m();
}

TEST(ArmLift, DisabledHoldsTheStartPoseBitForBit) {
  ArmLiftConfig c = enabled_config();
  c.enabled = false;
  ArmLift lift(c);
  const StateEstimate e = held(2.0);
  for (int i = 0; i < 100; ++i) {
    EXPECT_EQ(lift.force_rate_mps(e) + lift.prediction_rate_mps(e, 0.3), 0.0);
    lift.update(e, 0.1, kDt, true);
  }
  EXPECT_EQ(lift.lift_m(), 0.0);
  EXPECT_EQ(lift.hold_q_rad(0), e.reference_q_rad[0]);
  EXPECT_EQ(lift.hold_q_rad(1), e.reference_q_rad[1]);
}

// The hold rises along base z with the start orientation, one least-squares step per tick.
TEST(ArmLift, TheJointReferenceTracksTheRaisedHold) {
  ArmLiftConfig c = enabled_config();
  c.deflection_band_m = 0.2;
  ArmLift lift(c);
  lift.update(held(10.0), 0.0, kDt, true);  // start pose, load felt
  const model::ArmPose s0 = pose_of(0, left_of(kRight));
  const model::ArmPose s1 = pose_of(1, kRight);
  for (int i = 0; i < 400; ++i) {  // 2 s at 0.1 m/s; the band follows the grippers up
    lift.update(held(10.0, lift.lift_m() - carry_m(lift)), 0.1, kDt, true);
  }
  EXPECT_NEAR(lift.lift_m(), 0.2, 1e-9);
  for (std::size_t a = 0; a < 2; ++a) {
    const model::ArmPose p = pose_of(a, lift.hold_q_rad(a));
    const model::ArmPose& s = a == 0 ? s0 : s1;
    const Eigen::Vector3d want = s.position_m + Eigen::Vector3d(0.0, 0.0, 0.2);
    EXPECT_LT((p.position_m - want).norm(), 1e-3) << a;
    const Eigen::AngleAxisd turn(p.rotation.transpose() * s.rotation);
    EXPECT_LT(std::fabs(turn.angle()), 1e-3) << a;
  }
}

TEST(ArmLift, TheForceTermRestoresTheCarriedShare) {
  ArmLift lift(enabled_config());
  lift.update(held(10.0), 0.0, kDt, true);
  const double k = lift.stiffness_z_n_per_m();
  // Baxter's carry pose with the simulation's joint stiffness: ~310 N/m for both arms.
  EXPECT_GT(k, 200.0);
  EXPECT_LT(k, 500.0);
  EXPECT_EQ(lift.force_rate_mps(held(10.0)), 0.0);
  // Less upward force than carried: the table rose above the hold, the hold follows it up.
  EXPECT_NEAR(lift.force_rate_mps(held(6.0)), 4.0 / (k * 0.1), 1e-12);
  EXPECT_NEAR(lift.force_rate_mps(held(13.0)), -3.0 / (k * 0.1), 1e-12);
  // A person lifting faster than the hold pulls the force negative: still a load.
  EXPECT_GT(lift.force_rate_mps(held(-40.0)), 0.0);
  EXPECT_NEAR(lift.force_error_z_n(held(6.0)), -4.0, 1e-12);
}

TEST(ArmLift, ThePredictionAddsItsGainTimesVz) {
  ArmLiftConfig c = enabled_config();
  c.gain = 0.5;
  ArmLift lift(c);
  lift.update(held(10.0), 0.0, kDt, true);
  EXPECT_NEAR(lift.prediction_rate_mps(held(10.0), 0.2), 0.1, 1e-12);
  EXPECT_EQ(lift.prediction_rate_mps(held(10.0), kNaN), 0.0);  // no prediction
  EXPECT_EQ(lift.prediction_rate_mps(held(0.5), 0.2), 0.0);    // no load
}

// With nothing on the grippers the force term would raise the hold, the unloaded arm would follow
// it and so on: no lift before a load was felt, and none while it is gone.
TEST(ArmLift, NoLoadNoLift) {
  ArmLift lift(enabled_config());
  for (int i = 0; i < 200; ++i) {
    const StateEstimate empty = held(0.3);
    lift.update(empty, lift.force_rate_mps(empty), kDt, true);
  }
  EXPECT_EQ(lift.lift_m(), 0.0);
  lift.update(held(10.0), 0.0, kDt, true);  // the table is taken
  EXPECT_GT(lift.force_rate_mps(held(6.0)), 0.0);
  for (int i = 0; i < 50; ++i) lift.update(held(1.0), 0.0, kDt, true);  // and let go of
  EXPECT_EQ(lift.force_rate_mps(held(1.0)), 0.0);
  // An effort bias of 3 N afterwards is above the loss threshold but below the engaging one: the
  // unloaded arm would follow a rising hold, so the lift must not act on it.
  for (int i = 0; i < 200; ++i) {
    const StateEstimate bias = held(3.0, lift.lift_m());
    lift.update(bias, lift.force_rate_mps(bias), kDt, true);
  }
  EXPECT_EQ(lift.lift_m(), 0.0);
}

// A one-tick spike of the reading moves the hold by at most 10 mm, and a closed loop with the
// arms' spring (F_z = k_z x deflection, the grippers held) settles back to the carried share.
TEST(ArmLift, RateLimitedAndSettlesOnTheCarriedShare) {
  ArmLift lift(enabled_config());
  lift.update(held(10.0), 0.0, kDt, true);
  lift.update(held(-500.0), lift.force_rate_mps(held(-500.0)), kDt, true);
  EXPECT_NEAR(lift.lift_m(), 0.01, 1e-12);
  const double k = lift.stiffness_z_n_per_m();
  const double rise_m = -0.02;  // the table held 2 cm below the start
  for (int i = 0; i < 400; ++i) {
    const StateEstimate e = held(k * (lift.lift_m() - rise_m), rise_m);
    lift.update(e, lift.force_rate_mps(e), kDt, true);
  }
  EXPECT_NEAR(k * (lift.lift_m() - rise_m), 10.0, 1e-3);
}

TEST(ArmLift, TheBandBoundsTheHoldWhateverTheForceReads) {
  ArmLift lift(enabled_config());
  lift.update(held(10.0), 0.0, kDt, true);
  const double lo = carry_m(lift) - 0.05;
  const double hi = carry_m(lift) + 0.05;
  for (int i = 0; i < 400; ++i) {  // a reading 90 N too high: the force term wants it far down
    const StateEstimate e = held(100.0);
    lift.update(e, lift.force_rate_mps(e), kDt, true);
    ASSERT_GE(lift.lift_m(), lo - 1e-12) << i;
  }
  EXPECT_NEAR(lift.lift_m(), lo, 1e-12);
  for (int i = 0; i < 400; ++i) {  // and one far too low
    const StateEstimate e = held(-80.0);
    lift.update(e, lift.force_rate_mps(e), kDt, true);
    ASSERT_LE(lift.lift_m(), hi + 1e-12) << i;
  }
  EXPECT_NEAR(lift.lift_m(), hi, 1e-12);
  // The grippers drop 0.2 m: the hold left above the band comes down at 1 mm per tick, not at once.
  const double before = lift.lift_m();
  lift.update(held(10.0, -0.2), 0.0, kDt, true);
  EXPECT_NEAR(lift.lift_m(), before - 0.001, 1e-12);
}

TEST(ArmLift, ClampedAtMaxLift) {
  ArmLiftConfig c = enabled_config();
  c.deflection_band_m = 0.2;
  ArmLift lift(c);
  lift.update(held(10.0), 0.0, kDt, true);
  for (int i = 0; i < 400; ++i) {
    lift.update(held(10.0, lift.lift_m() - carry_m(lift)), 1.0, kDt, true);
  }
  EXPECT_EQ(lift.lift_m(), 0.3);
}

TEST(ArmLift, InactiveNaNAndANewStartPose) {
  ArmLift lift(enabled_config());
  lift.update(held(10.0), 0.0, kDt, true);
  lift.update(held(10.0), 0.5, kDt, true);
  const double l = lift.lift_m();
  EXPECT_NEAR(l, 0.0025, 1e-12);
  lift.update(held(10.0), 0.5, kDt, false);  // a stop holds the measured pose: stand still
  lift.update(held(10.0), kNaN, kDt, true);  // a NaN never reaches the hold
  EXPECT_EQ(lift.lift_m(), l);
  StateEstimate moved = held(10.0);
  moved.reference_q_rad[1][3] += 0.1;  // re-captured reference: start again from it
  lift.update(moved, 0.0, kDt, true);
  EXPECT_EQ(lift.lift_m(), 0.0);
  EXPECT_EQ(lift.hold_q_rad(1), moved.reference_q_rad[1]);
  StateEstimate none;
  lift.update(none, 0.5, kDt, true);
  EXPECT_EQ(lift.lift_m(), 0.0);
}

TEST(ArmLift, ConfigErrorsNameTheField) {
  const auto err = [](void (*edit)(ArmLiftConfig&)) {
    ArmLiftConfig c = enabled_config();
    edit(c);
    const char* e = validate(c);
    return std::string(e == nullptr ? "" : e);
  };
  EXPECT_EQ(err([](ArmLiftConfig&) {}), "");
  EXPECT_EQ(err([](ArmLiftConfig& c) { c.gain = 1.5; }).rfind("lift.gain:", 0), 0u);
  EXPECT_EQ(
      err([](ArmLiftConfig& c) { c.carried_force_n = 0.0; }).rfind("lift.carried_force_n:", 0), 0u);
  EXPECT_EQ(err([](ArmLiftConfig& c) { c.force_time_s = 0.0; }).rfind("lift.force_time_s:", 0), 0u);
  EXPECT_EQ(
      err([](ArmLiftConfig& c) { c.deflection_band_m = kNaN; }).rfind("lift.deflection_band_m:", 0),
      0u);
  EXPECT_EQ(err([](ArmLiftConfig& c) { c.max_lift_m = 0.6; }).rfind("lift.max_lift_m:", 0), 0u);
  // Disabled, no share is needed.
  EXPECT_EQ(err([](ArmLiftConfig& c) {
              c.enabled = false;
              c.carried_force_n = 0.0;
            }),
            "");
}

// The controller: follow holds the start pose whatever the force; intent raises the hold, and a
// hold the safety monitor did not send freezes it.
TEST(ArmLift, InTheController) {
  ControllerConfig c;
  c.lift = enabled_config();
  est::Prediction p{};
  StateEstimate e = held(10.0);
  e.valid = true;
  c.mode = ControlMode::follow;
  Controller follow(c);
  follow.step(e, p, 0);
  e = held(4.0);
  e.valid = true;
  for (int i = 0; i < 50; ++i) follow.step(e, p, 0);
  EXPECT_EQ(follow.output().lift_m, 0.0);
  EXPECT_EQ(follow.output().arm[1].position_rad, e.reference_q_rad[1]);

  c.mode = ControlMode::intent;
  Controller intent(c);
  StateEstimate e0 = held(10.0);
  e0.valid = true;
  intent.step(e0, p, 0);
  for (int i = 0; i < 10; ++i) {
    intent.step(e, p, 0);  // no prediction: the force term alone, it needs none
    intent.arms_commanded(intent.output().arm, true);
  }
  const double raised = intent.output().lift_m;
  EXPECT_GT(raised, 0.0);
  EXPECT_NE(intent.output().arm[1].position_rad, e.reference_q_rad[1]);
  std::array<hal::JointCommand, hal::kArms> stopped = intent.output().arm;
  stopped[0].position_rad[0] += 0.01;    // a stop holding the measured pose
  intent.arms_commanded(stopped, true);  // running, but a clamp cut the hold
  intent.step(e, p, 0);
  EXPECT_EQ(intent.output().lift_m, raised);
  intent.arms_commanded(stopped, false);  // a stop: the lift rests, the next start is the start
  intent.step(e, p, 0);
  EXPECT_EQ(intent.output().lift_m, 0.0);
  EXPECT_EQ(intent.output().arm[1].position_rad, e.reference_q_rad[1]);
}

// The displacement limit is measured from the hold while running: a table carried 0.2 m up by the
// lift is no displacement, the same height without it is, and so it is before running (the arms
// then hold the measured pose). A lift beyond the lift's own range (0.5 m) is not credited, and a
// NaN is a fault.
bool displaced_at(double lift_m, double rise_m, bool running) {
  SafetyConfig sc = safety_test::no_rate_limit();
  sc.max_gripper_displacement_m = 0.1;
  safety_test::Rig r(sc);
  if (running) {
    r.to_running();
    if (r.mon.state() != SafetyState::running) return false;
  }
  r.est.gripper_displacement_m[0] = r.est.gripper_displacement_m[1] = {0.0, 0.0, rise_m};
  r.cmd.lift_m = lift_m;
  r.step();
  for (int i = 0; i < r.mon.fault_count(); ++i) {
    if (std::string(r.mon.fault_at(i).name) == fault::kGripperDisplacement) return true;
  }
  return false;
}

TEST(ArmLift, TheSafetyMonitorMeasuresFromTheHoldWhileRunning) {
  EXPECT_FALSE(displaced_at(0.2, 0.2, true));
  EXPECT_TRUE(displaced_at(0.0, 0.2, true));
  EXPECT_TRUE(displaced_at(0.2, 0.2, false));  // not running: from the start pose
  EXPECT_TRUE(displaced_at(0.8, 0.8, true));   // credited 0.5 m at most
  EXPECT_TRUE(displaced_at(kNaN, 0.0, true));  // a NaN lift is a fault
}

}  // namespace
}  // namespace tandem::ctrl
