#include "hal/sim/dyad_motion.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace tandem::sim {
namespace {

// A plan with one sub-movement and no tremor or lag, to compare against textbook formulas.
TrialPlan single(SubMovement m) {
  TrialPlan p;
  p.style.tremor_m = 0.0;
  p.lag_s = 0.0;
  p.start = {1.0, -2.0, 0.75, 0.3};
  p.moves.push_back(m);
  p.duration_s = m.t0_s + 2.0 * m.duration_s + m.cruise_s + 1.0;
  return p;
}

TEST(MinJerk, ProfileMatchesFlashHogan) {
  EXPECT_DOUBLE_EQ(MinJerk::pos(0.0), 0.0);
  EXPECT_DOUBLE_EQ(MinJerk::pos(1.0), 1.0);
  EXPECT_DOUBLE_EQ(MinJerk::pos(0.5), 0.5);
  EXPECT_NEAR(MinJerk::vel(0.5), 1.875, 1e-12);  // peak speed = 1.875 D / T
  EXPECT_DOUBLE_EQ(MinJerk::vel(0.0), 0.0);
  EXPECT_DOUBLE_EQ(MinJerk::acc(0.0), 0.0);
  EXPECT_DOUBLE_EQ(MinJerk::acc(1.0), 0.0);
  EXPECT_NEAR(MinJerk::acc(0.5), 0.0, 1e-12);
  for (double tau = 0.05; tau < 1.0; tau += 0.05) {
    EXPECT_NEAR(MinJerk::pos(tau), 10 * std::pow(tau, 3) - 15 * std::pow(tau, 4) + 6 * std::pow(tau, 5), 1e-12);
    EXPECT_NEAR(MinJerk::pos(tau) + MinJerk::pos(1.0 - tau), 1.0, 1e-12);  // symmetric
  }
}

TEST(DyadMotion, MinJerkSubMovementHasAnalyticProfile) {
  SubMovement m;
  m.t0_s = 1.0;
  m.duration_s = 2.0;
  m.delta = {0.8, -0.4, 0.2, 0.5};
  const TrialPlan p = single(m);
  for (double t = 0.0; t < 4.0; t += 0.01) {
    const double tau = std::clamp((t - 1.0) / 2.0, 0.0, 1.0);
    const double s = 10 * std::pow(tau, 3) - 15 * std::pow(tau, 4) + 6 * std::pow(tau, 5);
    const double ds = (30 * tau * tau - 60 * std::pow(tau, 3) + 30 * std::pow(tau, 4)) / 2.0;
    const double dds = (60 * tau - 180 * tau * tau + 120 * std::pow(tau, 3)) / 4.0;
    const TablePose q = leader_at(p, t);
    EXPECT_NEAR(q.x_m, 1.0 + 0.8 * s, 1e-12);
    EXPECT_NEAR(q.y_m, -2.0 - 0.4 * s, 1e-12);
    EXPECT_NEAR(q.yaw_rad, 0.3 + 0.5 * s, 1e-12);
    EXPECT_NEAR(q.vx_mps, 0.8 * ds, 1e-12);
    EXPECT_NEAR(q.vz_mps, 0.2 * ds, 1e-12);
    EXPECT_NEAR(q.ax_mps2, 0.8 * dds, 1e-12);
  }
  EXPECT_NEAR(leader_at(p, 2.0).vx_mps, 1.875 * 0.8 / 2.0, 1e-12);
}

TEST(DyadMotion, CruiseHoldsConstantSpeedAndCoversItsDistance) {
  SubMovement m;
  m.kind = SubMovement::Kind::cruise;
  m.t0_s = 0.5;
  m.duration_s = 1.0;  // ramp
  m.cruise_s = 3.0;
  m.delta = {3.2, 0.0, 0.0, 0.0};  // V = 3.2 / (1 + 3) = 0.8 m/s
  const TrialPlan p = single(m);
  for (double t = 1.5; t <= 4.5; t += 0.1) {
    EXPECT_NEAR(leader_at(p, t).vx_mps, 0.8, 1e-12);
    EXPECT_NEAR(leader_at(p, t).ax_mps2, 0.0, 1e-12);
  }
  EXPECT_NEAR(leader_at(p, 1.5).x_m, 1.0 + 0.4, 1e-12);  // ramp covers V Ta / 2
  EXPECT_NEAR(leader_at(p, 5.5).x_m, 1.0 + 3.2, 1e-12);
  EXPECT_NEAR(leader_at(p, 9.0).x_m, 1.0 + 3.2, 1e-12);
  EXPECT_NEAR(leader_at(p, 5.5).vx_mps, 0.0, 1e-12);
}

// Velocity and acceleration are closed form; check them against finite differences of the
// position on real plans (all tasks, both followers), which covers oscillation and tremor.
TEST(DyadMotion, DerivativesMatchFiniteDifferences) {
  const DyadStyle style = sample_style(7, 3);
  for (int k = 0; k < kTaskCount; ++k) {
    for (Follower f : {Follower::sighted, Follower::blindfolded}) {
      const TrialPlan p = plan_trial(static_cast<Task>(k), style, f, 100 + static_cast<std::uint64_t>(k));
      const double h = 1e-5;
      double worst_v = 0, worst_a = 0;
      for (double t = 0.01; t < p.duration_s; t += 0.0137) {
        const TablePose a = pose_at(p, t - h), b = pose_at(p, t), c = pose_at(p, t + h);
        worst_v = std::max({worst_v, std::abs((c.x_m - a.x_m) / (2 * h) - b.vx_mps),
                            std::abs((c.y_m - a.y_m) / (2 * h) - b.vy_mps),
                            std::abs((c.z_m - a.z_m) / (2 * h) - b.vz_mps),
                            std::abs((c.yaw_rad - a.yaw_rad) / (2 * h) - b.yaw_rate_rps)});
        // Acceleration may jump where a cruise ramp starts or ends; a central difference that
        // straddles such a jump is wrong by half of it, so take the best of the central and the
        // two one-sided differences (at most one of them can straddle the jump).
        const auto fd = [&](double va, double vb, double vc, double acc) {
          return std::min({std::abs((vc - va) / (2 * h) - acc), std::abs((vc - vb) / h - acc),
                           std::abs((vb - va) / h - acc)});
        };
        worst_a = std::max({worst_a, fd(a.vx_mps, b.vx_mps, c.vx_mps, b.ax_mps2),
                            fd(a.vy_mps, b.vy_mps, c.vy_mps, b.ay_mps2),
                            fd(a.vz_mps, b.vz_mps, c.vz_mps, b.az_mps2)});
      }
      EXPECT_LT(worst_v, 1e-5) << task_name(p.task);
      EXPECT_LT(worst_a, 1e-3) << task_name(p.task);
    }
  }
}

TEST(DyadMotion, DeterministicForSeedAndDifferentAcrossSeeds) {
  const DyadStyle s1 = sample_style(42, 5), s2 = sample_style(42, 5), s3 = sample_style(42, 6);
  EXPECT_EQ(s1.peak_speed_mps, s2.peak_speed_mps);
  EXPECT_NE(s1.peak_speed_mps, s3.peak_speed_mps);
  const TrialPlan a = plan_trial(Task::hallway_left, s1, Follower::sighted, 9);
  const TrialPlan b = plan_trial(Task::hallway_left, s2, Follower::sighted, 9);
  const TrialPlan c = plan_trial(Task::hallway_left, s1, Follower::sighted, 10);
  ASSERT_EQ(a.moves.size(), b.moves.size());
  EXPECT_EQ(a.duration_s, b.duration_s);
  for (double t = 0; t < a.duration_s; t += 0.25) {
    EXPECT_EQ(pose_at(a, t).x_m, pose_at(b, t).x_m);
    EXPECT_EQ(pose_at(a, t).vy_mps, pose_at(b, t).vy_mps);
  }
  EXPECT_NE(pose_at(a, a.duration_s).x_m, pose_at(c, c.duration_s).x_m);
}

TEST(DyadMotion, StylesStayInTheStudysRanges) {
  for (int d = 0; d < 200; ++d) {
    const DyadStyle s = sample_style(1, d);
    EXPECT_GE(s.peak_speed_mps, 0.3);
    EXPECT_LE(s.peak_speed_mps, 1.2);
    EXPECT_GE(s.lag_s, 0.15);
    EXPECT_LE(s.lag_s, 0.30);
  }
}

TEST(DyadMotion, TasksMoveTheTableAsNamedAndRestAtTheEnds) {
  const DyadStyle s = sample_style(3, 0);
  auto net = [&](Task t) {
    const TrialPlan p = plan_trial(t, s, Follower::sighted, 5);
    const TablePose a = pose_at(p, 0.0), b = pose_at(p, p.duration_s);
    EXPECT_LT(std::abs(b.vx_mps) + std::abs(b.vy_mps) + std::abs(b.vz_mps), 0.01) << task_name(t);
    EXPECT_LT(std::abs(a.vx_mps) + std::abs(a.vy_mps), 0.01) << task_name(t);
    EXPECT_GT(p.duration_s, 8.0);
    EXPECT_LT(p.duration_s, 40.0);
    return std::array<double, 4>{b.x_m - a.x_m, b.y_m - a.y_m, b.z_m - a.z_m, b.yaw_rad - a.yaw_rad};
  };
  EXPECT_GT(net(Task::lateral_left)[1], 0.8);
  EXPECT_LT(net(Task::lateral_right)[1], -0.8);
  EXPECT_GT(net(Task::forward)[0], 1.5);
  EXPECT_LT(net(Task::backward)[0], -1.0);
  EXPECT_GT(net(Task::rotate_ccw)[3], 1.0);
  EXPECT_LT(net(Task::rotate_cw)[3], -1.0);
  EXPECT_NEAR(net(Task::lift_forward)[2], 0.0, 0.05);  // up and back down
  // The lift reaches at least 10 cm above the start.
  const TrialPlan lift = plan_trial(Task::lift_forward, s, Follower::sighted, 5);
  double top = 0;
  for (double t = 0; t < lift.duration_s; t += 0.05) top = std::max(top, pose_at(lift, t).z_m - lift.start[2]);
  EXPECT_GT(top, 0.10);
}

TEST(DyadMotion, BlindfoldedFollowerLagsLongerAndMovesSlower) {
  double lag_s = 0, lag_b = 0, vmax_s = 0, vmax_b = 0;
  // Mean forward speed of the leader's end: peaks are set by random corrections on top of the
  // walk, and the follower's own (larger, when blindfolded) corrections would mask the pace.
  auto peak = [](const TrialPlan& p) {
    double v = 0;
    int n = 0;
    for (double t = 0; t < p.duration_s; t += 0.01, ++n) v += std::abs(leader_at(p, t).vx_mps);
    return v / n;
  };
  for (int d = 0; d < 10; ++d) {
    const DyadStyle s = sample_style(11, d);
    const TrialPlan a = plan_trial(Task::forward, s, Follower::sighted, 20 + static_cast<std::uint64_t>(d));
    const TrialPlan b = plan_trial(Task::forward, s, Follower::blindfolded, 20 + static_cast<std::uint64_t>(d));
    EXPECT_GT(b.lag_s, a.lag_s);
    lag_s += a.lag_s;
    lag_b += b.lag_s;
    vmax_s += peak(a);
    vmax_b += peak(b);
  }
  EXPECT_GT(lag_b, 1.3 * lag_s);
  EXPECT_LT(vmax_b, 0.95 * vmax_s);
}

// The follower walks the leader's path lag_s later with its own gait phase and its own
// corrections: without those it is exactly the lagged leader.
TEST(DyadMotion, TableCentreIsTheMeanOfLeaderAndLaggedFollower) {
  TrialPlan p = plan_trial(Task::lateral_left, sample_style(2, 2), Follower::sighted, 3);
  double worst_own_m = 0;
  for (double t = 1.0; t < p.duration_s; t += 0.05) {
    EXPECT_NEAR(pose_at(p, t).y_m, 0.5 * (leader_at(p, t).y_m + follower_at(p, t).y_m), 1e-12);
    worst_own_m = std::max(worst_own_m, std::abs(follower_at(p, t).y_m - leader_at(p, t - p.lag_s).y_m));
  }
  EXPECT_GT(worst_own_m, 1e-3);  // the follower really moves on its own
  // but only by corrections, not a different path (lateral_left walks 0.5-1.8 m per move, a few
  // moves): the follower's corrections are N(0, 13-29 cm) x 1.15 each, half undone by the next,
  // so their running offset is 0.27 m here. The bound is above the largest of 1000 plans of
  // this style (seeds 1-1000: median 0.34 m, max 0.83 m), because aarch64's libm draws a
  // different plan from the same seed (under v3 it gave 0.325 m where x86 gave 0.30 m).
  EXPECT_LT(worst_own_m, 0.85);
  std::erase_if(p.moves, [](const SubMovement& m) { return m.follower_only; });
  p.style.sway_m = p.style.bounce_m = p.style.surge_m = p.style.tremor_m = 0.0;
  for (double t = 1.0; t < p.duration_s; t += 0.5) {
    const double want = 0.5 * (leader_at(p, t).y_m + leader_at(p, t - p.lag_s).y_m);
    EXPECT_NEAR(pose_at(p, t).y_m, want, 1e-12);
  }
}

TEST(DyadMotion, TaskNamesRoundTrip) {
  for (int k = 0; k < kTaskCount; ++k) {
    Task t{};
    ASSERT_TRUE(parse_task(task_name(static_cast<Task>(k)), t));
    EXPECT_EQ(static_cast<int>(t), k);
  }
  Task t{};
  EXPECT_FALSE(parse_task("moonwalk", t));
  Follower f{};
  EXPECT_TRUE(parse_follower("blindfolded", f));
  EXPECT_EQ(f, Follower::blindfolded);
  EXPECT_FALSE(parse_follower("asleep", f));
}

}  // namespace
}  // namespace tandem::sim
