#include "app/metrics.hpp"

#include <cmath>

namespace tandem::app {

double RmsAccumulator::rms() const {
  return n_ ? std::sqrt(sum_sq_ / static_cast<double>(n_)) : 0.0;
}

double base_velocity_error_mps(const model::BaseTwist& t, double px, double py, double vx,
                               double vy) {
  const double at_px = t.vx_mps - t.wz_radps * py;
  const double at_py = t.vy_mps + t.wz_radps * px;
  return std::hypot(at_px - vx, at_py - vy);
}

namespace {
constexpr int kRing = PredictionScorer::kSteps + 1;
}

void PredictionScorer::add_measurement(const est::Sample& measured) {
  measured_[static_cast<std::size_t>(measurements_ % kRing)] = {measured[0], measured[1],
                                                                 measured[2]};
  ++measurements_;
  // The oldest pending prediction is complete when kSteps samples followed it.
  while (pending_count_ > 0) {
    const auto oldest = static_cast<std::size_t>(pending_head_);
    const std::uint64_t after = made_at_[oldest];
    if (measurements_ < after + kSteps) break;
    double err = 0;
    for (int h = 0; h < kSteps; ++h) {
      const auto& m = measured_[static_cast<std::size_t>((after + static_cast<std::uint64_t>(h)) % kRing)];
      const auto& p = pending_[oldest][static_cast<std::size_t>(h)];
      for (int a = 0; a < 3; ++a) {
        const double d = static_cast<double>(p[static_cast<std::size_t>(a)]) -
                         static_cast<double>(m[static_cast<std::size_t>(a)]);
        err += d * d;
      }
    }
    const double mse = err / (3.0 * kSteps);
    if (std::isfinite(mse)) {
      sum_ += mse;
      ++scored_;
    }
    pending_head_ = (pending_head_ + 1) % kRing;
    --pending_count_;
  }
}

void PredictionScorer::add_prediction(const est::Prediction& p) {
  if (pending_count_ == kRing) return;  // cannot happen with one prediction per measurement
  const auto slot = static_cast<std::size_t>((pending_head_ + pending_count_) % kRing);
  for (int h = 0; h < kSteps; ++h) {
    const auto& row = p[static_cast<std::size_t>(h)];
    pending_[slot][static_cast<std::size_t>(h)] = {row[0], row[1], row[2]};
  }
  made_at_[slot] = measurements_;  // predicts measurements measurements_ .. +kSteps-1
  ++pending_count_;
}

void PredictionScorer::break_chain() {
  pending_count_ = 0;
  pending_head_ = 0;
}

}  // namespace tandem::app
