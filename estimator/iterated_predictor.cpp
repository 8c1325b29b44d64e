#include "estimator/iterated_predictor.hpp"

#include <cstddef>
#include <cstring>
#include <sstream>
#include <stdexcept>

#include "estimator/horizon.hpp"
#include "estimator/prefetch.hpp"
#include "estimator/scaler.hpp"

namespace tandem::est {
namespace {

constexpr int kPad = MlpFloat::kRowsPad;

const Scaler& checked_scaler(const MlpWeights& w) {
  const int c = first_invalid_channel(w.scaler);
  if (c >= 0) {
    std::ostringstream m;
    m << "MlpWeights.scaler channel " << c << ": expected a finite mean and a finite std > 0";
    throw std::invalid_argument(m.str());
  }
  return w.scaler;
}

void store_row(const Scaler& s, const float* z, Sample& out) {
  Sample zs;
  std::memcpy(zs.data(), z, sizeof(Sample));
  out = denormalize(s, zs);
}

}  // namespace

FloatPlainPredictor::FloatPlainPredictor(const MlpWeights& w)
    : mlp_(w),
      scaler_(checked_scaler(w)),
      rollout_(new float[static_cast<std::size_t>(kWindow + kMaxHorizon) * kChannels]()) {}

void FloatPlainPredictor::push(const Sample& x) { window_.push(normalize(scaler_, x)); }

void FloatPlainPredictor::predict(int horizon, Prediction& out) {
  horizon = clamp_horizon(horizon);
  float* buf = rollout_.get();
  std::memcpy(buf, window_.data(), sizeof(float) * kInputs);
  for (int s = 0; s < horizon; ++s) {
    float* next = buf + static_cast<std::ptrdiff_t>(kWindow + s) * kChannels;
    mlp_.forward(buf + static_cast<std::ptrdiff_t>(s) * kChannels, next);
    store_row(scaler_, next, out[static_cast<std::size_t>(s)]);
  }
}

FloatIteratedPredictor::FloatIteratedPredictor(const MlpWeights& w)
    : mlp_(w),
      scaler_(checked_scaler(w)),
      r_(new float[static_cast<std::size_t>(kWindow) * kPad]()),
      predicted_(new float[static_cast<std::size_t>(kMaxHorizon) * kChannels]()) {}

float* FloatIteratedPredictor::slot(int j) const {
  const int s = base_ + j < kWindow ? base_ + j : base_ + j - kWindow;
  return r_.get() + static_cast<std::ptrdiff_t>(s) * kPad;
}

void FloatIteratedPredictor::reset() {
  std::memset(r_.get(), 0, sizeof(float) * static_cast<std::size_t>(kWindow) * kPad);
  base_ = 0;
  count_ = 0;
}

void FloatIteratedPredictor::push(const Sample& x) {
  const Sample z = normalize(scaler_, x);
  // The old R_0 leaves the window and its slot comes back as R_149, which so far holds nothing.
  std::memset(slot(0), 0, sizeof(float) * kPad);
  base_ = base_ + 1 == kWindow ? 0 : base_ + 1;
  // Position k of layer 1 multiplies x(t+1) for the step whose window ends k places after it.
  for (int k = 0; k < kWindow; ++k) mlp_.layer1_accumulate(k, 1, z.data(), slot(kWindow - 1 - k));
  if (count_ < kWindow) ++count_;
}

void FloatIteratedPredictor::predict(int horizon, Prediction& out) {
  horizon = clamp_horizon(horizon);
  float* pred = predicted_.get();
  alignas(32) float acc[kPad];
  for (int j = 0; j < horizon; ++j) {
    std::memcpy(acc, slot(j), sizeof acc);
    // Step j's window ends with the j samples predicted so far, at positions 150-j..149.
    if (j > 0) mlp_.layer1_accumulate(kWindow - j, j, pred, acc);
    float* next = pred + static_cast<std::ptrdiff_t>(j) * kChannels;
    mlp_.head(acc, next);
    store_row(scaler_, next, out[static_cast<std::size_t>(j)]);
  }
}

void FloatPlainPredictor::prefetch() const {
  mlp_.prefetch();
  touch_lines(rollout_.get(),
              sizeof(float) * static_cast<std::size_t>(kWindow + kMaxHorizon) * kChannels);
}

void FloatIteratedPredictor::prefetch() const {
  mlp_.prefetch();
  touch_lines(r_.get(), sizeof(float) * static_cast<std::size_t>(kWindow) * kPad);
  touch_lines(predicted_.get(), sizeof(float) * static_cast<std::size_t>(kMaxHorizon) * kChannels);
}

}  // namespace tandem::est
