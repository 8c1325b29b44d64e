#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "estimator/types.hpp"

namespace tandem::est {

enum class Activation : std::uint8_t { relu = 0, tanh = 1 };

// Per-channel z-score of the training set: z = (x - mean) / std.
struct Scaler {
  std::array<float, kChannels> mean{};
  std::array<float, kChannels> std{};  // > 0
};

// The float network as loaded from a model file or produced by the trainer. This is the
// start-up representation (heap is fine here); the runtime predictors copy it into their
// own static storage. Layer l has out x in weights, row-major: w[l][o * in + i].
// Layer 0 input index is position * kChannels + channel, position 0 = oldest sample.
struct MlpWeights {
  static constexpr int kLayers = kHiddenLayers + 1;
  static constexpr std::array<int, kLayers + 1> kSizes = {kInputs, kHidden, kHidden, kHidden,
                                                           kChannels};
  Activation activation = Activation::relu;
  Scaler scaler{};
  std::array<std::vector<float>, kLayers> w;  // sizes kSizes[l+1] * kSizes[l]
  std::array<std::vector<float>, kLayers> b;  // sizes kSizes[l+1]
};

}  // namespace tandem::est
