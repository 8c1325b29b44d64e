#pragma once
#include <array>
#include <cstddef>

namespace tandem::est {

// The paper's shapes: 150 past samples (0.75 s at 200 Hz) of 6 channels in, 50 steps out.
inline constexpr int kWindow = 150;
inline constexpr int kChannels = 6;  // vx, vy, vz [m/s], ax, ay, az [m/s^2]
inline constexpr int kInputs = kWindow * kChannels;  // 900, index = position * 6 + channel
inline constexpr int kHidden = 100;
inline constexpr int kHiddenLayers = 3;
inline constexpr int kHorizon = 50;      // what the controller uses (0.25 s)
inline constexpr int kMaxHorizon = 100;  // what evaluation asks for (0.5 s)
inline constexpr double kSamplePeriodS = 0.005;

using Sample = std::array<float, kChannels>;
// Row h is the prediction h+1 steps ahead; only the first `horizon` rows are written.
using Prediction = std::array<Sample, kMaxHorizon>;

}  // namespace tandem::est
