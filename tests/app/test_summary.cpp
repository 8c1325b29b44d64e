// The run summary reports what the predictor did: the guard's record, and the fixed-point
// network's clamps (null when the network is not fixed point).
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
}

TEST(Summary, FloatRunHasNoFixedPointCounters) {
  const RunSummary s = run(PredictorKind::float_mlp);
  EXPECT_FALSE(s.fixed_saturation.fixed);
  EXPECT_NE(to_json(s).find("\"fixed_point_saturation\": null"), std::string::npos);
}

}  // namespace
