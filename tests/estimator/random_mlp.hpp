#pragma once
// Test inputs shared by e2's estimator tests and the rollout benchmark: seeded random networks
// of the paper's shape and a smooth, table-like 6-channel signal. Header-only so it does not
// end up in every estimator test executable.
#include <cmath>
#include <cstdint>

#include "estimator/mlp_weights.hpp"
#include "estimator/types.hpp"
#include "hal/sim/rng.hpp"

namespace tandem::est::testing {

// Uniform weights with variance gain^2 / fan_in (gain 1 keeps tanh layers in their linear-ish
// range, sqrt(2) is He init for relu), small biases, a scaler far from identity so that a
// missing or doubled (de)normalisation shows up.
inline MlpWeights random_mlp(std::uint64_t seed, Activation act, double gain) {
  sim::Rng rng(seed);
  MlpWeights w;
  w.activation = act;
  for (int c = 0; c < kChannels; ++c) {
    w.scaler.mean[static_cast<std::size_t>(c)] = static_cast<float>(rng.uniform(-0.5, 0.5));
    w.scaler.std[static_cast<std::size_t>(c)] = static_cast<float>(rng.uniform(0.3, 2.0));
  }
  for (int l = 0; l < MlpWeights::kLayers; ++l) {
    const auto in = static_cast<std::size_t>(MlpWeights::kSizes[static_cast<std::size_t>(l)]);
    const auto out = static_cast<std::size_t>(MlpWeights::kSizes[static_cast<std::size_t>(l) + 1]);
    const double a = gain * std::sqrt(3.0 / static_cast<double>(in));
    auto& wl = w.w[static_cast<std::size_t>(l)];
    auto& bl = w.b[static_cast<std::size_t>(l)];
    wl.resize(in * out);
    bl.resize(out);
    for (auto& v : wl) v = static_cast<float>(rng.uniform(-a, a));
    for (auto& v : bl) v = static_cast<float>(rng.uniform(-0.1, 0.1));
  }
  return w;
}

// Velocity and its derivative per axis, a few slow sines plus a little deterministic jitter:
// roughly what a carried table does (|v| < 1 m/s, |a| < 3 m/s^2).
inline Sample table_signal(long tick, std::uint64_t seed) {
  const double t = static_cast<double>(tick) * kSamplePeriodS;
  Sample s{};
  for (int axis = 0; axis < 3; ++axis) {
    const double f1 = 0.3 + 0.2 * axis, f2 = 1.1 + 0.3 * axis;
    const double ph = static_cast<double>((seed >> (8 * axis)) & 0xFF) / 40.0;
    const double w1 = 2 * 3.14159265358979 * f1, w2 = 2 * 3.14159265358979 * f2;
    const double jitter =
        0.01 * std::sin(static_cast<double>(tick) * 1.7 + static_cast<double>(axis));
    s[static_cast<std::size_t>(axis)] =
        static_cast<float>(0.5 * std::sin(w1 * t + ph) + 0.2 * std::sin(w2 * t) + jitter);
    s[static_cast<std::size_t>(axis + 3)] =
        static_cast<float>(0.5 * w1 * std::cos(w1 * t + ph) + 0.2 * w2 * std::cos(w2 * t));
  }
  return s;
}

}  // namespace tandem::est::testing
