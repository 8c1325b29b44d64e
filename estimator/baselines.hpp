#pragma once
#include <memory>

#include "estimator/predictor.hpp"
#include "estimator/window.hpp"

namespace tandem::est {

// The paper's polynomial baseline: per channel, the least-squares polynomial of degree 8 through
// the 150 samples of the window, evaluated 1..horizon steps past the newest one. The sample
// times never change, so the whole fit-and-extrapolate is one fixed linear map P (kMaxHorizon x
// kWindow): prediction[h] = sum_k P[h][k] * window[k]. P is built once at construction in
// double from a Householder QR of the Legendre basis on time scaled to [-1, 1] (the monomial
// normal equations on raw sample indices would have a condition number beyond 1e30) and
// applied in double, because extrapolation amplifies rounding: sum_k |P[h][k]| grows to ~1e5
// at h = 100. The fit spans the whole window: a shorter span extrapolates further relative to
// itself (h / span) and measured worse on the dyad data (docs/results.md); the Legendre basis on
// [-1, 1] with QR gives the same least-squares fit as any other affine time scaling (e.g.
// [-1, 0]), only better conditioned.
class Poly8Predictor final : public Predictor {
 public:
  static constexpr int kDegree = 8;

  Poly8Predictor();
  const char* name() const override { return "poly8"; }
  void reset() override { window_.reset(); }
  void push(const Sample& x) override { window_.push(x); }
  bool ready() const override { return window_.full(); }
  void predict(int horizon, Prediction& out) override;

  // P[h][k]: weight of window position k (0 = oldest) in the prediction h+1 steps ahead.
  double weight(int h, int k) const;
  // sum_k |P[h][k]|: how much the prediction h+1 steps ahead can magnify noise on the window.
  double amplification(int h) const;

 private:
  Window window_;                 // SI units: the fit is invariant to per-channel scaling
  std::unique_ptr<double[]> p_;   // kMaxHorizon x kWindow, row-major
};

// Constant velocity: every future velocity equals the newest measured one. The acceleration
// channels are predicted as zero, the acceleration that "constant velocity" implies (repeating
// the last measured acceleration would contradict the velocity rows). ready() follows the same
// rule as every other predictor (a full window since reset) so they can be swapped freely.
class ConstVelPredictor final : public Predictor {
 public:
  const char* name() const override { return "const_vel"; }
  void reset() override { count_ = 0; }
  void push(const Sample& x) override;
  bool ready() const override { return count_ == kWindow; }
  void predict(int horizon, Prediction& out) override;

 private:
  Sample last_{};
  int count_ = 0;
};

}  // namespace tandem::est
