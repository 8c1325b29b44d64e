// The run summary reports what the predictor did: the guard's record, and the fixed-point
// network's clamps (null when the network is not fixed point); and the interaction measures.
#include <gtest/gtest.h>

#include <atomic>

#include "app/summary.hpp"
#include "sim_fixture.hpp"

using namespace tandem;
using namespace tandem::app;
using namespace tandem::app::testing;

namespace {

RunSummary run(PredictorKind kind) {
  Config c = sim_config("forward", 3.0, ctrl::ControlMode::intent);
  c.model.predictor = kind;
  auto sys = make_system(c);
  if (!sys) return {};
  std::atomic<bool> stop{false};
  sys->run(stop);
  sys->finish();
  return sys->summary();
}

TEST(Summary, FixedPointRunReportsItsClampsAndTheGuard) {
  const RunSummary s = run(PredictorKind::fixed_mlp);
  ASSERT_TRUE(s.fixed_saturation.fixed);
  // A shipped-model run on the motion model stays inside the quantisation range.
  EXPECT_EQ(s.fixed_saturation.input + s.fixed_saturation.output, 0u);
  for (auto h : s.fixed_saturation.hidden) EXPECT_EQ(h, 0u);
  EXPECT_TRUE(s.guard.enabled);
  EXPECT_GT(s.guard.scored_steps, 0u);
  const std::string j = to_json(s);
  EXPECT_NE(j.find("\"fixed_point_saturation\": {\"input\": 0, \"hidden\": [0, 0, 0], \"output\": 0}"),
            std::string::npos) << j;
  EXPECT_NE(j.find("\"guard\": {\"fallback_fraction\": "), std::string::npos) << j;
  EXPECT_NE(j.find("\"risk_limited_fraction\": "), std::string::npos) << j;
}

// A whole forward carry in follow mode: the person leads, so they put work into the robot and
// the robot runs behind them; every pHRI measure is there, one key per line.
TEST(Summary, ReportsTheInteractionMeasuresOfAWholeTask) {
  auto sys = make_system(sim_config("forward", kDurationPlan, ctrl::ControlMode::follow));
  ASSERT_TRUE(sys);
  std::atomic<bool> stop{false};
  sys->run(stop);
  sys->finish();
  const RunSummary s = sys->summary();
  EXPECT_GE(s.peak_interaction_force_n, s.rms_interaction_force_n);
  EXPECT_GT(s.rms_interaction_force_n, 0.0);
  // The net horizontal force: the drag, without the weight share and the arms' squeeze.
  EXPECT_GT(s.rms_planar_force_n, 1.0);
  EXPECT_LT(s.rms_planar_force_n, s.rms_interaction_force_n);
  ASSERT_TRUE(s.human_work_j && s.human_positive_work_j);
  EXPECT_GT(*s.human_work_j, 0.0);
  EXPECT_GE(*s.human_positive_work_j, *s.human_work_j);
  // The person carries most of the 10 kg table: the soft arms hold ~10 N of its 98 N.
  ASSERT_TRUE(s.human_vertical_force_mean_n);
  EXPECT_GT(*s.human_vertical_force_mean_n, 70.0);
  EXPECT_LT(*s.human_vertical_force_mean_n, 98.1);
  ASSERT_TRUE(s.lag_s && s.lag_correlation);
  EXPECT_GT(*s.lag_s, 0.0);  // the follower is late, never early
  EXPECT_LT(*s.lag_s, 0.6);
  EXPECT_GT(*s.lag_correlation, 0.9);
  EXPECT_LE(*s.lag_correlation, 1.0 + 1e-12);
  ASSERT_TRUE(s.base_jerk_rms_mps3);
  EXPECT_GT(*s.base_jerk_rms_mps3, 0.0);
  EXPECT_LT(*s.base_jerk_rms_mps3, 50.0);
  ASSERT_TRUE(s.time_to_complete_s);  // it ends at the goal (test_closed_loop.cpp)
  const double plan_s = sys->backend().plan_duration_s();
  EXPECT_GT(*s.time_to_complete_s, 0.5 * plan_s);
  EXPECT_LT(*s.time_to_complete_s, plan_s + 1.0);
  const std::string j = to_json(s);
  for (const char* key : {"peak_interaction_force_n", "rms_planar_force_n", "human_work_j",
                          "human_positive_work_j", "human_vertical_force_mean_n", "lag_s",
                          "lag_correlation", "base_jerk_rms_mps3", "time_to_complete_s"}) {
    const std::string line = "\n  \"" + std::string(key) + "\": ";
    const std::size_t at = j.find(line);
    ASSERT_NE(at, std::string::npos) << key << " in " << j;
    EXPECT_NE(j.compare(at + line.size(), 4, "null"), 0) << key;
  }
}

// Without ground truth (the real robot) the simulator's measures are null, not 0.
TEST(Summary, GroundTruthMeasuresAreNullWithoutAReference) {
  const std::string j = to_json(RunSummary{});
  for (const char* key : {"human_work_j", "human_positive_work_j", "human_vertical_force_mean_n",
                          "lag_s", "lag_correlation", "base_jerk_rms_mps3", "time_to_complete_s"}) {
    EXPECT_NE(j.find("\n  \"" + std::string(key) + "\": null,\n"), std::string::npos) << key;
  }
  EXPECT_NE(j.find("\n  \"peak_interaction_force_n\": 0,\n"), std::string::npos) << j;
  EXPECT_NE(to_text(RunSummary{})
                .find("  interaction: peak force 0 N, rms planar (net horizontal) force 0 N\n"),
            std::string::npos);
  EXPECT_NE(j.find("\n  \"tank\": {\"enabled\": false, "), std::string::npos) << j;
}

TEST(Summary, FloatRunHasNoFixedPointCounters) {
  const RunSummary s = run(PredictorKind::float_mlp);
  EXPECT_FALSE(s.fixed_saturation.fixed);
  EXPECT_NE(to_json(s).find("\"fixed_point_saturation\": null"), std::string::npos);
}

}  // namespace
