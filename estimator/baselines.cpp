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
#include <algorithm>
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

// Sample position k (0 = oldest fitted sample, possibly beyond the fit span) on the scaled time
// axis where the `span` fitted samples span [-1, 1].
double scaled_time(int k, int span) {
  return (2.0 * k - (span - 1)) / static_cast<double>(span - 1);
}

// The fit-and-extrapolate map of a degree-`degree` least-squares polynomial through `span`
// equally spaced samples, evaluated 1..kMaxHorizon steps past the newest: out[h * span + k].
void build_poly_map(int degree, int span, double* out) {
  const int terms = degree + 1;
  Eigen::MatrixXd basis(span, terms);
  double row[PolyPredictor::kMaxDegree + 1];
  for (int k = 0; k < span; ++k) {
    legendre_row(scaled_time(k, span), degree, row);
    for (int n = 0; n < terms; ++n) basis(k, n) = row[n];
  }
  // coefficients = pinv(basis) * window; QR gives pinv without squaring the condition number.
  const Eigen::MatrixXd pinv = basis.householderQr().solve(Eigen::MatrixXd::Identity(span, span));
  Eigen::MatrixXd future(kMaxHorizon, terms);
  for (int h = 0; h < kMaxHorizon; ++h) {
    legendre_row(scaled_time(span + h, span), degree, row);
    for (int n = 0; n < terms; ++n) future(h, n) = row[n];
  }
  const Eigen::MatrixXd map = future * pinv;
  for (int h = 0; h < kMaxHorizon; ++h)
    for (int k = 0; k < span; ++k)
      out[static_cast<std::size_t>(h) * static_cast<std::size_t>(span) +
          static_cast<std::size_t>(k)] = map(h, k);
}

// Applies a map built by build_poly_map to the newest `span` samples of `x` (kWindow samples,
// oldest first).
void apply_poly_map(const double* map, int span, const float* x, int horizon, Prediction& out) {
  const float* first = x + static_cast<std::ptrdiff_t>(kWindow - span) * kChannels;
  for (int h = 0; h < horizon; ++h) {
    const double* row = map + static_cast<std::ptrdiff_t>(h) * span;
    double acc[kChannels] = {};
    for (int k = 0; k < span; ++k)
      for (int c = 0; c < kChannels; ++c)
        acc[c] += row[k] * static_cast<double>(first[k * kChannels + c]);
    for (int c = 0; c < kChannels; ++c)
      out[static_cast<std::size_t>(h)][static_cast<std::size_t>(c)] = static_cast<float>(acc[c]);
  }
}

}  // namespace

Poly8Predictor::Poly8Predictor() : p_(new double[static_cast<std::size_t>(kMaxHorizon) * kWindow]) {
  build_poly_map(kDegree, kWindow, p_.get());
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
  apply_poly_map(p_.get(), kWindow, window_.data(), clamp_horizon(horizon), out);
}

PolyPredictor::PolyPredictor(int degree, int span_samples)
    : degree_(std::clamp(degree, 0, kMaxDegree)),
      span_(std::clamp(span_samples, std::max(2, degree_ + 1), kWindow)),
      p_(new double[static_cast<std::size_t>(kMaxHorizon) * static_cast<std::size_t>(span_)]) {
  build_poly_map(degree_, span_, p_.get());
}

double PolyPredictor::amplification(int h) const {
  double s = 0.0;
  for (int k = 0; k < span_; ++k)
    s += std::abs(p_[static_cast<std::size_t>(h) * static_cast<std::size_t>(span_) +
                     static_cast<std::size_t>(k)]);
  return s;
}

void PolyPredictor::predict(int horizon, Prediction& out) {
  apply_poly_map(p_.get(), span_, window_.data(), clamp_horizon(horizon), out);
}

void ConstVelPredictor::predict(int horizon, Prediction& out) {
  horizon = clamp_horizon(horizon);
  Sample s{};
  constexpr int kVelocityChannels = 3;  // vx, vy, vz come first (types.hpp)
  for (int c = 0; c < kVelocityChannels; ++c) s[static_cast<std::size_t>(c)] = last_[static_cast<std::size_t>(c)];
  for (int h = 0; h < horizon; ++h) out[static_cast<std::size_t>(h)] = s;
}

void ConstAccelPredictor::predict(int horizon, Prediction& out) {
  horizon = clamp_horizon(horizon);
  constexpr std::size_t kAxes = 3;  // channel c is a velocity, c + 3 its acceleration (types.hpp)
  for (int h = 0; h < horizon; ++h) {
    const double ahead_s = (h + 1) * kSamplePeriodS;
    Sample& s = out[static_cast<std::size_t>(h)];
    for (std::size_t c = 0; c < kAxes; ++c) {
      const double a = static_cast<double>(last_[c + kAxes]);
      s[c] = static_cast<float>(static_cast<double>(last_[c]) + a * ahead_s);
      s[c + kAxes] = last_[c + kAxes];
    }
  }
}

}  // namespace tandem::est
