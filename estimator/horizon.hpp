#pragma once
#include "estimator/types.hpp"

namespace tandem::est {

// Predictors never throw on the tick path, so an out-of-range horizon is clamped to the rows a
// Prediction has (1..kMaxHorizon) instead of being rejected.
constexpr int clamp_horizon(int horizon) {
  return horizon < 1 ? 1 : (horizon > kMaxHorizon ? kMaxHorizon : horizon);
}

}  // namespace tandem::est
