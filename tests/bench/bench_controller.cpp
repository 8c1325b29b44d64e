// One controller step per mode, side by side (intent is the baseline preview and the arms' lift
// are compared with): what the whole-horizon plan and the lift's joint-reference step cost in the
// tick. Same estimate and a varying prediction each
// iteration so that nothing is folded away.
#include <benchmark/benchmark.h>

#include "control/controller.hpp"

namespace {

using namespace tandem;

void step_mode(benchmark::State& state, ctrl::ControlMode mode, bool lift = false) {
  ctrl::ControllerConfig c;
  c.mode = mode;
  c.lift.enabled = lift;
  c.lift.carried_force_n = 10.0;
  ctrl::Controller controller(c);
  ctrl::StateEstimate e;
  // The simulation's carry pose (hal/sim/sim_world.cpp), the left arm mirrored.
  e.reference_q_rad[1] = {0.7308, -0.3977, 0.1141, 1.1975, -0.1499, 0.7790, 0.0968};
  e.reference_q_rad[0] = e.reference_q_rad[1];
  for (std::size_t j : {0u, 2u, 4u, 6u}) e.reference_q_rad[0][j] = -e.reference_q_rad[0][j];
  e.arms_valid = e.odometry_valid = e.reference_set = e.filter_ready = e.valid = true;
  e.forces_valid = true;
  e.gripper_position_m[0] = {0.7, 0.2, 0.1};
  e.gripper_position_m[1] = {0.7, -0.2, 0.1};
  e.sample[0] = 0.4f;
  est::Prediction p{};
  // The lift takes hold of the table on its first step; start timing after it.
  e.gripper_force_n[0][2] = e.gripper_force_n[1][2] = 4.0;
  for (int i = 0; i < 10; ++i) controller.step(e, p, 0);
  float phase = 0.0f;
  for (auto _ : state) {
    phase = phase < 1.0f ? phase + 0.001f : 0.0f;  // rows stay within 0.45 m/s: always used
    for (int k = 0; k < est::kHorizon; ++k) {
      p[static_cast<std::size_t>(k)][0] = 0.4f + 0.001f * static_cast<float>(k) * phase;
    }
    // A vertical force around the carried share keeps the lift moving (and its reference step
    // running) every iteration.
    e.gripper_force_n[0][2] = e.gripper_force_n[1][2] = 4.0 + 2.0 * static_cast<double>(phase);
    benchmark::DoNotOptimize(controller.step(e, p, est::kHorizon).twist_cmd);
  }
  if (!controller.output().feedforward_used) state.SkipWithError("the feed-forward was refused");
  if (lift && controller.output().lift_m == 0.0) state.SkipWithError("the lift did not move");
}

void BM_ControllerStepIntent(benchmark::State& state) {
  step_mode(state, ctrl::ControlMode::intent);
}
BENCHMARK(BM_ControllerStepIntent)->Unit(benchmark::kMicrosecond);

void BM_ControllerStepPreview(benchmark::State& state) {
  step_mode(state, ctrl::ControlMode::preview);
}
BENCHMARK(BM_ControllerStepPreview)->Unit(benchmark::kMicrosecond);

void BM_ControllerStepIntentLift(benchmark::State& state) {
  step_mode(state, ctrl::ControlMode::intent, true);
}
BENCHMARK(BM_ControllerStepIntentLift)->Unit(benchmark::kMicrosecond);

}  // namespace
