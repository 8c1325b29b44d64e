#include "estimator/kalman.hpp"

#include <cstddef>

#include "estimator/horizon.hpp"

namespace tandem::est {
namespace {

constexpr std::size_t kAxes = 3;  // channel c is a velocity, c + 3 its acceleration (types.hpp)
constexpr double kDt = kSamplePeriodS;

}  // namespace

KalmanCvPredictor::KalmanCvPredictor(const KalmanNoise& noise) : noise_(noise) {}

void KalmanCvPredictor::push(const Sample& x) {
  const double r = noise_.r_var_mps2;
  for (std::size_t c = 0; c < kAxes; ++c) {
    const double z = static_cast<double>(x[c]);
    if (count_ == 0) {
      // The first measurement is the best prior there is; its variance is the sensor's.
      v_[c] = z;
      p_[c] = r;
      continue;
    }
    const double pp = p_[c] + noise_.q_psd * kDt;
    const double k = pp / (pp + r);
    v_[c] += k * (z - v_[c]);
    p_[c] = (1.0 - k) * pp;
  }
  if (count_ < kWindow) ++count_;
}

void KalmanCvPredictor::predict(int horizon, Prediction& out) {
  horizon = clamp_horizon(horizon);
  Sample s{};
  for (std::size_t c = 0; c < kAxes; ++c) s[c] = static_cast<float>(v_[c]);
  for (int h = 0; h < horizon; ++h) out[static_cast<std::size_t>(h)] = s;
}

KalmanCaPredictor::KalmanCaPredictor(const KalmanNoise& noise) : noise_(noise) {}

void KalmanCaPredictor::push(const Sample& x) {
  const double r = noise_.r_var_mps2;
  const double q = noise_.q_psd;
  // Discretised white jerk over one period (Van Loan): q * [dt^3/3, dt^2/2; dt^2/2, dt].
  const double qvv = q * kDt * kDt * kDt / 3.0, qva = q * kDt * kDt / 2.0, qaa = q * kDt;
  for (std::size_t c = 0; c < kAxes; ++c) {
    Axis& s = x_[c];
    const double z = static_cast<double>(x[c]);
    if (count_ == 0) {
      s.v = z;
      s.a = static_cast<double>(x[c + kAxes]);
      // a from one velocity difference would have variance 2 r / dt^2: a prior of that size
      // lets the first few measurements correct it.
      s.pvv = r;
      s.pva = 0.0;
      s.paa = 2.0 * r / (kDt * kDt);
      continue;
    }
    // Time update with F = [1, dt; 0, 1].
    const double v = s.v + kDt * s.a;
    const double pvv = s.pvv + 2.0 * kDt * s.pva + kDt * kDt * s.paa + qvv;
    const double pva = s.pva + kDt * s.paa + qva;
    const double paa = s.paa + qaa;
    // Measurement update with H = [1, 0].
    const double sv = pvv + r;
    const double kv = pvv / sv, ka = pva / sv;
    const double innovation = z - v;
    s.v = v + kv * innovation;
    s.a += ka * innovation;
    // (I - K H) P, written out so it stays symmetric by construction.
    s.pvv = (1.0 - kv) * pvv;
    s.pva = (1.0 - kv) * pva;
    s.paa = paa - ka * pva;
  }
  if (count_ < kWindow) ++count_;
}

void KalmanCaPredictor::predict(int horizon, Prediction& out) {
  horizon = clamp_horizon(horizon);
  for (int h = 0; h < horizon; ++h) {
    const double ahead_s = (h + 1) * kDt;
    Sample& s = out[static_cast<std::size_t>(h)];
    for (std::size_t c = 0; c < kAxes; ++c) {
      s[c] = static_cast<float>(x_[c].v + x_[c].a * ahead_s);
      s[c + kAxes] = static_cast<float>(x_[c].a);
    }
  }
}

}  // namespace tandem::est
