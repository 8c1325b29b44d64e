#pragma once
// Per-channel z-score of the model's training set (see Scaler in mlp_weights.hpp). The network
// sees and produces z-scores; predictors call these on every push and on every predicted row,
// so they are inline, allocation-free and branch-free.
#include <cmath>

#include "estimator/mlp_weights.hpp"
#include "estimator/types.hpp"

namespace tandem::est {

// z = (x - mean) / std. Division (not a stored reciprocal) so the result is the correctly
// rounded value the trainer's torch code computes from the same floats.
inline Sample normalize(const Scaler& s, const Sample& x) {
  Sample z;
  for (int c = 0; c < kChannels; ++c) z[c] = (x[c] - s.mean[c]) / s.std[c];
  return z;
}

// x = z * std + mean: the inverse of normalize() up to float rounding (the compiler may fuse
// it into one FMA, so two call sites can differ by one rounding).
inline Sample denormalize(const Scaler& s, const Sample& z) {
  Sample x;
  for (int c = 0; c < kChannels; ++c) x[c] = z[c] * s.std[c] + s.mean[c];
  return x;
}

// In place on `count` consecutive samples laid out position-major (position * kChannels +
// channel), e.g. a whole window or a batch of training rows.
inline void normalize_rows(const Scaler& s, float* rows, int count) {
  for (int r = 0; r < count; ++r)
    for (int c = 0; c < kChannels; ++c) {
      float& v = rows[r * kChannels + c];
      v = (v - s.mean[c]) / s.std[c];
    }
}

inline void denormalize_rows(const Scaler& s, float* rows, int count) {
  for (int r = 0; r < count; ++r)
    for (int c = 0; c < kChannels; ++c) {
      float& v = rows[r * kChannels + c];
      v = v * s.std[c] + s.mean[c];
    }
}

// -1 when every mean is finite and every std is finite and > 0; otherwise the first bad
// channel (the model loader turns it into a message naming the field).
inline int first_invalid_channel(const Scaler& s) {
  for (int c = 0; c < kChannels; ++c)
    if (!std::isfinite(s.mean[c]) || !std::isfinite(s.std[c]) || !(s.std[c] > 0.0f)) return c;
  return -1;
}

}  // namespace tandem::est
