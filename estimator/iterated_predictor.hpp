#pragma once
#include <memory>

#include "estimator/mlp_float.hpp"
#include "estimator/mlp_weights.hpp"
#include "estimator/predictor.hpp"
#include "estimator/window.hpp"

namespace tandem::est {

// The paper's rollout, done the obvious way: per step one full forward pass over the window of
// measured and already-predicted samples. The reference the reuse predictor must equal.
class FloatPlainPredictor final : public Predictor {
 public:
  // Throws std::invalid_argument naming the bad MlpWeights field (start-up only).
  explicit FloatPlainPredictor(const MlpWeights& w);
  const char* name() const override { return "float_plain"; }
  void reset() override { window_.reset(); }
  void push(const Sample& x) override;
  bool ready() const override { return window_.full(); }
  void predict(int horizon, Prediction& out) override;
  void prefetch() const override;

 private:
  MlpFloat mlp_;
  Scaler scaler_;
  Window window_;  // z-scored
  // Measured window followed by the predictions: step s reads kInputs floats from s samples in.
  std::unique_ptr<float[]> rollout_;
};

// The same rollout, carrying layer 1's contribution of measured samples from tick to tick.
// For rollout step j, R_j = sum_{k=0}^{149-j} W_k x(t-149+j+k) is the part of layer 1 that
// sees measured samples; when x(t+1) arrives, R_j(t+1) = R_{j+1}(t) + W_{149-j} x(t+1). The R
// are a ring of kWindow columns (slot of R_j moves down by one each tick), so a push is
// 150 small multiply-adds and no copy, and a step only multiplies its j predicted samples
// (one contiguous slab of W1) and runs layers 2..4: ~1.9 M multiply-adds per 50-step rollout
// instead of ~5.5 M. Every layer-1 sum sees its terms in the same order as in the plain pass
// (oldest position first, one fused multiply-add each), so on one build the two rollouts agree
// bit for bit, and nothing drifts: each R slot is zeroed when it re-enters as R_149. The
// measured samples themselves are not kept; the R ring is the whole state.
class FloatIteratedPredictor final : public Predictor {
 public:
  explicit FloatIteratedPredictor(const MlpWeights& w);
  const char* name() const override { return "float_reuse"; }
  void reset() override;
  void push(const Sample& x) override;
  bool ready() const override { return count_ == kWindow; }
  void predict(int horizon, Prediction& out) override;
  void prefetch() const override;

 private:
  float* slot(int j) const;  // R_j of the current tick

  MlpFloat mlp_;
  Scaler scaler_;
  std::unique_ptr<float[]> r_;          // kWindow x kRowsPad, ring
  std::unique_ptr<float[]> predicted_;  // kMaxHorizon x kChannels, z-scored, oldest first
  int base_ = 0;                        // slot index of R_0
  int count_ = 0;
};

}  // namespace tandem::est
