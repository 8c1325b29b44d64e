#include "estimator/baselines.hpp"

// With AVX-512 enabled (-march=native on hosts that have it) GCC 12 raises a false
// -Wmaybe-uninitialized inside Eigen's double-precision QR (the _mm512_undefined_* idiom).
// Clang has no such warning and rejects the unknown option under -Werror.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <Eigen/Dense>
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
#include <cmath>
#include <cstddef>

#include "estimator/horizon.hpp"

namespace tandem::est {
namespace {

// Legendre polynomials P_0..P_degree at tau by the three-term recurrence, which stays
// accurate outside [-1, 1] too (the extrapolated times reach tau ~ 2.3).
void legendre_row(double tau, int degree, double* row) {
  row[0] = 1.0;
  if (degree >= 1) row[1] = tau;
  for (int n = 1; n < degree; ++n)
    row[n + 1] = ((2.0 * n + 1.0) * tau * row[n] - n * row[n - 1]) / (n + 1.0);
}

// Sample position k (0 = oldest, possibly beyond the window) on the scaled time axis where the
// window spans [-1, 1].
double scaled_time(int k) {
  return (2.0 * k - (kWindow - 1)) / static_cast<double>(kWindow - 1);
}

}  // namespace

Poly8Predictor::Poly8Predictor()
    : p_(new double[static_cast<std::size_t>(kMaxHorizon) * kWindow]) {
  constexpr int kTerms = kDegree + 1;
  Eigen::MatrixXd basis(kWindow, kTerms);
  for (int k = 0; k < kWindow; ++k) {
    double row[kTerms];
    legendre_row(scaled_time(k), kDegree, row);
    for (int n = 0; n < kTerms; ++n) basis(k, n) = row[n];
  }
  // coefficients = pinv(basis) * window; QR gives pinv without squaring the condition number.
  const Eigen::MatrixXd pinv =
      basis.householderQr().solve(Eigen::MatrixXd::Identity(kWindow, kWindow));
  Eigen::MatrixXd future(kMaxHorizon, kTerms);
  for (int h = 0; h < kMaxHorizon; ++h) {
    double row[kTerms];
    legendre_row(scaled_time(kWindow + h), kDegree, row);
    for (int n = 0; n < kTerms; ++n) future(h, n) = row[n];
  }
  const Eigen::MatrixXd map = future * pinv;
  for (int h = 0; h < kMaxHorizon; ++h)
    for (int k = 0; k < kWindow; ++k)
      p_[static_cast<std::size_t>(h) * kWindow + static_cast<std::size_t>(k)] = map(h, k);
}

double Poly8Predictor::weight(int h, int k) const {
  return p_[static_cast<std::size_t>(h) * kWindow + static_cast<std::size_t>(k)];
}

double Poly8Predictor::amplification(int h) const {
  double s = 0.0;
  for (int k = 0; k < kWindow; ++k) s += std::abs(weight(h, k));
  return s;
}

void Poly8Predictor::predict(int horizon, Prediction& out) {
  horizon = clamp_horizon(horizon);
  const float* x = window_.data();
  for (int h = 0; h < horizon; ++h) {
    const double* row = p_.get() + static_cast<std::ptrdiff_t>(h) * kWindow;
    double acc[kChannels] = {};
    for (int k = 0; k < kWindow; ++k)
      for (int c = 0; c < kChannels; ++c)
        acc[c] += row[k] * static_cast<double>(x[k * kChannels + c]);
    for (int c = 0; c < kChannels; ++c)
      out[static_cast<std::size_t>(h)][static_cast<std::size_t>(c)] = static_cast<float>(acc[c]);
  }
}

void ConstVelPredictor::push(const Sample& x) {
  last_ = x;
  if (count_ < kWindow) ++count_;
}

void ConstVelPredictor::predict(int horizon, Prediction& out) {
  horizon = clamp_horizon(horizon);
  Sample s{};
  constexpr int kVelocityChannels = 3;  // vx, vy, vz come first (types.hpp)
  for (int c = 0; c < kVelocityChannels; ++c) s[static_cast<std::size_t>(c)] = last_[static_cast<std::size_t>(c)];
  for (int h = 0; h < horizon; ++h) out[static_cast<std::size_t>(h)] = s;
}

}  // namespace tandem::est
