#pragma once
// Kalman-filter baselines, what a robotics engineer would put in place of a learned predictor.
//
// Why velocity-only state: a Sample carries the causal filter's velocity and acceleration of the
// table, not its position, and only the velocity is scored, so the models live one integration
// lower than the textbook position models: "constant velocity" is a velocity random walk (state
// [v], white acceleration noise) and "constant acceleration" an integrated random walk (state
// [v, a], white jerk noise). Each axis (x, y, z) is an independent filter: the dyad motion
// model and the table's holonomic base give no coupling worth modelling for a baseline.
//
// Why only the velocity channel is measured: the Sample's acceleration is the causal filter's
// derivative of that same velocity, not an independent sensor; fusing it as a second
// measurement would count the same information twice and make the filter overconfident. It is
// used once, as the prior of `a` at the first sample after reset().
//
// The point prediction depends on q / r only (the initial covariance is r-scaled too), so a fit
// on prediction error can only determine that ratio; r still sets the reported covariance.
// Double precision inside, scalar arithmetic in a fixed order: deterministic, no allocation.
#include <array>

#include "estimator/predictor.hpp"

namespace tandem::est {

struct KalmanNoise {
  // Spectral density of the white driving noise: acceleration for the CV model [m^2/s^3], jerk
  // for the CA model [m^2/s^5].
  double q_psd = 1.0;
  // Variance of the velocity measurement [(m/s)^2].
  double r_var_mps2 = 1e-6;
};

// State [v] per axis; predict() holds the filtered velocity, accelerations predicted as zero
// (as ConstVelPredictor does).
class KalmanCvPredictor final : public Predictor {
 public:
  explicit KalmanCvPredictor(const KalmanNoise& noise = {});
  const char* name() const override { return "kalman_cv"; }
  void reset() override { count_ = 0; }
  void push(const Sample& x) override;
  bool ready() const override { return count_ == kWindow; }
  void predict(int horizon, Prediction& out) override;
  const KalmanNoise& noise() const { return noise_; }
  // Filtered velocity of an axis (0..2) and its variance, for tests.
  double velocity_mps(int axis) const { return v_[static_cast<std::size_t>(axis)]; }
  double variance(int axis) const { return p_[static_cast<std::size_t>(axis)]; }

 private:
  KalmanNoise noise_;
  std::array<double, 3> v_{};
  std::array<double, 3> p_{};
  int count_ = 0;
};

// State [v, a] per axis; predict() propagates v + a * h * dt and holds a (no measurement).
class KalmanCaPredictor final : public Predictor {
 public:
  explicit KalmanCaPredictor(const KalmanNoise& noise = {});
  const char* name() const override { return "kalman_ca"; }
  void reset() override { count_ = 0; }
  void push(const Sample& x) override;
  bool ready() const override { return count_ == kWindow; }
  void predict(int horizon, Prediction& out) override;
  const KalmanNoise& noise() const { return noise_; }
  double velocity_mps(int axis) const { return x_[static_cast<std::size_t>(axis)].v; }
  double accel_mps2(int axis) const { return x_[static_cast<std::size_t>(axis)].a; }

 private:
  struct Axis {
    double v = 0, a = 0;               // state
    double pvv = 0, pva = 0, paa = 0;  // symmetric covariance
  };
  KalmanNoise noise_;
  std::array<Axis, 3> x_{};
  int count_ = 0;
};

}  // namespace tandem::est
