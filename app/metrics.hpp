#pragma once
#include <array>
#include <cstdint>

#include "estimator/types.hpp"
#include "model/mecanum.hpp"

namespace tandem::app {

// Root mean square of a stream of non-negative magnitudes; allocation-free.
class RmsAccumulator {
 public:
  void add(double x) {
    sum_sq_ += x * x;
    ++n_;
  }
  double rms() const;
  std::uint64_t count() const { return n_; }

 private:
  double sum_sq_ = 0;
  std::uint64_t n_ = 0;
};

// How far the base's motion is from the intended motion of one point P of the table, compared
// like with like: the base's rigid-body velocity AT P (v + wz x p, p = P relative to the base
// origin) against P's intended velocity, everything in the base frame. Comparing the base
// ORIGIN's velocity with the table CENTRE's, as this metric once did, reads wz * |p| (about
// 1.4 m * wz here) in every turn even when the robot follows perfectly.
double base_velocity_error_mps(const model::BaseTwist& base_twist, double point_x_m,
                               double point_y_m, double intended_vx_mps, double intended_vy_mps);

// Scores each tick's velocity prediction once the measured samples it predicted have arrived:
// the prediction made after sample t is compared, step by step, with samples t+1 .. t+H, and its
// squared velocity error (mean over the H steps and the 3 axes) averaged over all predictions.
class PredictionScorer {
 public:
  static constexpr int kSteps = est::kHorizon;

  // Call once per tick, in this order: the measured sample of this tick, then (if one was made
  // from the window that now ends with it) this tick's prediction. A tick without a valid
  // measurement breaks the chain: pending predictions are discarded, not scored against gaps.
  void add_measurement(const est::Sample& measured);
  void add_prediction(const est::Prediction& p);
  void break_chain();

  double mse_mps2() const { return scored_ ? sum_ / static_cast<double>(scored_) : 0.0; }
  std::uint64_t scored() const { return scored_; }

 private:
  using Velocities = std::array<std::array<float, 3>, kSteps>;
  std::array<Velocities, kSteps + 1> pending_{};  // ring of predictions, oldest first
  std::array<std::uint64_t, kSteps + 1> made_at_{};  // measurement index they follow
  std::array<std::array<float, 3>, kSteps + 1> measured_{};  // ring of the last samples
  int pending_head_ = 0;
  int pending_count_ = 0;
  std::uint64_t measurements_ = 0;
  double sum_ = 0;
  std::uint64_t scored_ = 0;
};

}  // namespace tandem::app
