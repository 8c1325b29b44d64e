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

// The same least-squares extrapolation with a free degree and a fit span of the newest
// `span_samples` samples of the window, so that both can be chosen on training dyads
// (tools/data/baseline_fit.hpp) instead of taking the paper's 8 / 150. Poly8Predictor stays the
// paper's configuration (and keeps its tested map); PolyPredictor(8, kWindow) gives the same
// map. ready() still waits for a full window so every predictor starts scoring at the same
// sample.
class PolyPredictor final : public Predictor {
 public:
  static constexpr int kMaxDegree = 12;
  // Requires 0 <= degree <= kMaxDegree, degree + 1 <= span_samples <= kWindow, span_samples >= 2
  // (clamped otherwise).
  PolyPredictor(int degree, int span_samples);
  const char* name() const override { return "poly"; }
  void reset() override { window_.reset(); }
  void push(const Sample& x) override { window_.push(x); }
  bool ready() const override { return window_.full(); }
  void predict(int horizon, Prediction& out) override;

  int degree() const { return degree_; }
  int span_samples() const { return span_; }
  double amplification(int h) const;

 private:
  int degree_;
  int span_;
  Window window_;
  std::unique_ptr<double[]> p_;  // kMaxHorizon x span_, row-major, column 0 = oldest used sample
};

// The predictors that need only the newest sample. ready() follows the same rule as every
// other predictor (a full window since reset) so they can be swapped freely.
class LastSamplePredictor : public Predictor {
 public:
  void reset() override { count_ = 0; }
  void push(const Sample& x) override {
    last_ = x;
    if (count_ < kWindow) ++count_;
  }
  bool ready() const override { return count_ == kWindow; }

 protected:
  Sample last_{};
  int count_ = 0;
};

// Constant velocity: every future velocity equals the newest measured one. The acceleration
// channels are predicted as zero, the acceleration that "constant velocity" implies (repeating
// the last measured acceleration would contradict the velocity rows).
class ConstVelPredictor final : public LastSamplePredictor {
 public:
  const char* name() const override { return "const_vel"; }
  void predict(int horizon, Prediction& out) override;
};

// Constant acceleration: the newest measured velocity extrapolated with the newest measured
// acceleration, v(h) = v + a * h * dt; the acceleration rows repeat that acceleration, which is
// what the model assumes, so velocity and acceleration rows agree with each other.
class ConstAccelPredictor final : public LastSamplePredictor {
 public:
  const char* name() const override { return "const_accel"; }
  void predict(int horizon, Prediction& out) override;
};

}  // namespace tandem::est
