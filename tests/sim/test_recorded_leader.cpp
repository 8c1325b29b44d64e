#include "hal/sim/recorded_leader.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <optional>
#include <vector>

#include "hal/sim/rng.hpp"
#include "hal/sim/sim_robot.hpp"

namespace tandem::sim {
namespace {

using Vec3 = RecordedLeader::Vec3;
constexpr double kDt = 0.005;

// Rest rest_s, a minimum-jerk move of (dx, dy, dz) over move_s, rest rest_s; 200 Hz.
struct MinJerkLine {
  Vec3 start{0.3, -0.2, 0.8};
  Vec3 delta{1.2, -0.4, 0.1};
  double rest_s = 1.0, move_s = 3.0;
  double total_s() const { return 2 * rest_s + move_s; }
  Vec3 pos(double t) const {
    const double s = MinJerk::pos((t - rest_s) / move_s);
    return {start[0] + s * delta[0], start[1] + s * delta[1], start[2] + s * delta[2]};
  }
  double vel(double t, int k) const {
    return MinJerk::vel((t - rest_s) / move_s) / move_s * delta[static_cast<std::size_t>(k)];
  }
  double acc(double t, int k) const {
    return MinJerk::acc((t - rest_s) / move_s) / (move_s * move_s) * delta[static_cast<std::size_t>(k)];
  }
  std::vector<Vec3> grid() const {
    std::vector<Vec3> g;
    const auto n = static_cast<int>(std::lround(total_s() / kDt));
    for (int i = 0; i <= n; ++i) g.push_back(pos(i * kDt));
    return g;
  }
};

RecordedLeader make_or_fail(const std::vector<Vec3>& g) {
  std::string error;
  std::optional<RecordedLeader> r = RecordedLeader::make(g, {}, error);
  if (!r) {
    ADD_FAILURE() << error;
    std::abort();
  }
  return *r;
}

// Run time at which the recording's time t_rec plays, outside the ramps.
double run_time(const RecordedLeader& r, double t_rec) {
  return r.config().hold_s + 0.5 * r.config().blend_s + t_rec;
}

TEST(RecordedLeader, VelocityAndAccelerationOfAMinimumJerkLine) {
  const MinJerkLine line;
  const RecordedLeader r = make_or_fail(line.grid());
  // The ramps (half a blend_s of the recording each) lie in the line's rests.
  ASSERT_GE(line.rest_s, 0.5 * r.config().blend_s);
  EXPECT_NEAR(r.duration_s(), r.config().hold_s + line.total_s() + r.config().blend_s, 1e-9);
  double max_p = 0, max_v = 0, max_a = 0;
  // Off the grid too (the world queries every substep).
  for (double t = 0.0; t <= line.total_s(); t += 0.0013) {
    const TablePose p = r.at(run_time(r, t));
    const Vec3 want = line.pos(t);
    max_p = std::max(
        {max_p, std::abs(p.x_m - want[0]), std::abs(p.y_m - want[1]), std::abs(p.z_m - want[2])});
    max_v = std::max({max_v, std::abs(p.vx_mps - line.vel(t, 0)), std::abs(p.vy_mps - line.vel(t, 1)),
                      std::abs(p.vz_mps - line.vel(t, 2))});
    max_a = std::max({max_a, std::abs(p.ax_mps2 - line.acc(t, 0)), std::abs(p.ay_mps2 - line.acc(t, 1)),
                      std::abs(p.az_mps2 - line.acc(t, 2))});
  }
  // Peaks: 0.75 m/s, 0.77 m/s^2 along x.
  EXPECT_LT(max_p, 1e-3);
  EXPECT_LT(max_v, 5e-3);
  // The jerk of a minimum-jerk move steps at its start and end; the 4 Hz smoothing rounds that
  // kink in the acceleration (measured 0.037 m/s^2).
  EXPECT_LT(max_a, 0.05);
}

TEST(RecordedLeader, StartsAtRestAndBlendsIntoAMovingRecording) {
  // A recording that is already walking at 1 m/s on its first and last sample.
  std::vector<Vec3> g;
  for (int i = 0; i <= 800; ++i) g.push_back({2.0 + 1.0 * i * kDt, 1.0, 0.7});
  const RecordedLeader r = make_or_fail(g);
  const RecordedLeaderConfig& c = r.config();
  for (double t : {-1.0, 0.0, 0.2, c.hold_s}) {
    const TablePose p = r.at(t);
    EXPECT_NEAR(p.x_m, 2.0, 1e-6) << t;
    EXPECT_NEAR(p.vx_mps, 0.0, 1e-12) << t;
    EXPECT_NEAR(p.ax_mps2, 0.0, 1e-12) << t;
    EXPECT_DOUBLE_EQ(p.yaw_rad, 0.0);
  }
  // Continuous velocity, never faster than recorded; a minimum-jerk speed ramp to 1 m/s over
  // blend_s peaks at 1.875 / blend_s m/s^2. The path itself in between.
  double prev_v = 0, max_dv = 0, max_v = 0, max_a = 0;
  for (double t = 0.0; t <= r.duration_s() + 0.5; t += 0.0005) {
    const TablePose p = r.at(t);
    max_dv = std::max(max_dv, std::abs(p.vx_mps - prev_v));
    max_v = std::max(max_v, p.vx_mps);
    max_a = std::max(max_a, std::abs(p.ax_mps2));
    prev_v = p.vx_mps;
  }
  EXPECT_LT(max_dv, 0.002);
  EXPECT_LT(max_v, 1.0 + 1e-6);
  EXPECT_LT(max_a, 1.875 / c.blend_s + 0.01);
  const TablePose mid = r.at(run_time(r, 2.0));
  EXPECT_NEAR(mid.vx_mps, 1.0, 1e-6);
  EXPECT_NEAR(mid.x_m, 4.0, 1e-6);
  EXPECT_NEAR(r.duration_s(), c.hold_s + 4.0 + c.blend_s, 1e-9);
  // Ends at rest on the recording's last position, and stays there.
  for (double t : {r.duration_s(), r.duration_s() + 3.0}) {
    const TablePose p = r.at(t);
    EXPECT_NEAR(p.x_m, 6.0, 1e-6);
    EXPECT_NEAR(p.vx_mps, 0.0, 1e-9);
  }
  EXPECT_NEAR(r.plan().start[0], 2.0, 1e-6);
  EXPECT_DOUBLE_EQ(r.plan().start[3], 0.0);
  EXPECT_TRUE(r.plan().moves.empty());
}

TEST(RecordedLeader, SmoothsCaptureNoise) {
  // 0.3 mm of white noise: a raw central difference would give ~0.04 m/s of velocity noise.
  MinJerkLine line;
  std::vector<Vec3> g = line.grid();
  Rng rng(7);
  for (Vec3& p : g) {
    for (double& v : p) v += 0.0003 * rng.normal();
  }
  const RecordedLeader r = make_or_fail(g);
  double sq = 0;
  int n = 0;
  for (double t = 0.5; t < line.total_s() - 0.5; t += kDt) {
    const TablePose p = r.at(run_time(r, t));
    const double e = p.vx_mps - line.vel(t, 0);
    sq += e * e;
    ++n;
  }
  EXPECT_LT(std::sqrt(sq / n), 0.004);
}

TEST(RecordedLeader, RefusesShortRecordingsAndBadConfigs) {
  std::string error;
  std::vector<Vec3> g(300, Vec3{0, 0, 0});  // 1.495 s
  EXPECT_FALSE(RecordedLeader::make(g, {}, error));
  EXPECT_NE(error.find("recording of 1.495 s is too short, expected at least 2.000 s"), std::string::npos)
      << error;
  EXPECT_FALSE(RecordedLeader::make({}, {}, error));
  RecordedLeaderConfig c;
  c.smoothing_cutoff_hz = 150.0;
  EXPECT_FALSE(RecordedLeader::make(MinJerkLine{}.grid(), c, error));
  EXPECT_NE(error.find("smoothing_cutoff_hz"), std::string::npos) << error;
  c = {};
  c.min_duration_s = 1.0;  // < blend_s
  EXPECT_NE(validate(c), nullptr);
  EXPECT_EQ(validate(RecordedLeaderConfig{}), nullptr);
}

TEST(RecordedLeader, WorldStartsAtRestWithIntentOnTheSettledTable) {
  const MinJerkLine line;
  const RecordedLeader r = make_or_fail(line.grid());
  SimRobot robot(SimRobotConfig{}, 3, r);
  const SimWorld& w = robot.world();
  EXPECT_TRUE(w.recorded_leader());
  EXPECT_DOUBLE_EQ(w.plan().duration_s, r.duration_s());
  const TablePose in = w.human_intent();
  EXPECT_NEAR(in.x_m, w.table().position_m.x(), 1e-12);
  EXPECT_NEAR(in.y_m, w.table().position_m.y(), 1e-12);
  EXPECT_NEAR(in.z_m, w.table().position_m.z(), 1e-12);
  EXPECT_NEAR(in.yaw_rad, w.table().yaw_rad, 1e-12);
  EXPECT_EQ(in.vx_mps, 0.0);
  EXPECT_LT(w.table().velocity_mps.norm(), 1e-3);
  // The recorded path, shifted by the start-up offsets (no rotation): the goal is the
  // recording's last position relative to its first.
  const TablePose goal = w.human_intent_at(w.plan().duration_s);
  EXPECT_NEAR(goal.x_m - in.x_m, line.delta[0], 1e-9);
  EXPECT_NEAR(goal.y_m - in.y_m, line.delta[1], 1e-9);
  EXPECT_NEAR(goal.z_m - in.z_m, line.delta[2], 1e-9);
  EXPECT_NEAR(goal.yaw_rad, in.yaw_rad, 1e-12);
}

}  // namespace
}  // namespace tandem::sim
