// One controller step per mode, side by side (intent is the baseline preview is compared with):
// what the whole-horizon plan costs in the tick. Same estimate and a varying prediction each
// iteration so that nothing is folded away.
#include <benchmark/benchmark.h>

#include "control/controller.hpp"

namespace {

using namespace tandem;

void step_mode(benchmark::State& state, ctrl::ControlMode mode) {
  ctrl::ControllerConfig c;
  c.mode = mode;
  ctrl::Controller controller(c);
  ctrl::StateEstimate e;
  e.arms_valid = e.odometry_valid = e.reference_set = e.filter_ready = e.valid = true;
  e.forces_valid = true;
  e.gripper_position_m[0] = {0.7, 0.2, 0.1};
  e.gripper_position_m[1] = {0.7, -0.2, 0.1};
  e.sample[0] = 0.4f;
  est::Prediction p{};
  float phase = 0.0f;
  for (auto _ : state) {
    phase = phase < 1.0f ? phase + 0.001f : 0.0f;  // rows stay within 0.45 m/s: always used
    for (int k = 0; k < est::kHorizon; ++k) {
      p[static_cast<std::size_t>(k)][0] = 0.4f + 0.001f * static_cast<float>(k) * phase;
    }
    benchmark::DoNotOptimize(controller.step(e, p, est::kHorizon).twist_cmd);
  }
  if (!controller.output().feedforward_used) state.SkipWithError("the feed-forward was refused");
}

void BM_ControllerStepIntent(benchmark::State& state) {
  step_mode(state, ctrl::ControlMode::intent);
}
BENCHMARK(BM_ControllerStepIntent)->Unit(benchmark::kMicrosecond);

void BM_ControllerStepPreview(benchmark::State& state) {
  step_mode(state, ctrl::ControlMode::preview);
}
BENCHMARK(BM_ControllerStepPreview)->Unit(benchmark::kMicrosecond);

}  // namespace
