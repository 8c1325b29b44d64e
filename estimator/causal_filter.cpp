#include "estimator/causal_filter.hpp"

#include <cmath>

namespace tandem::est {
namespace {
constexpr double kPi = 3.14159265358979323846;

bool usable_cutoff(double fc_hz, double dt_s) {
  // Below Nyquist with margin, or the prewarped design degenerates.
  return std::isfinite(fc_hz) && fc_hz > 0.0 && fc_hz < 0.45 / dt_s;
}
}  // namespace

const char* validate(const CausalFilterConfig& c) {
  if (!std::isfinite(c.sample_period_s) || !(c.sample_period_s > 0.0) || c.sample_period_s > 1.0)
    return "sample_period_s: expected a number in (0, 1] s";
  if (!usable_cutoff(c.position_cutoff_hz, c.sample_period_s))
    return "position_cutoff_hz: expected 0 < fc < 0.45 / sample_period_s";
  if (!usable_cutoff(c.velocity_cutoff_hz, c.sample_period_s))
    return "velocity_cutoff_hz: expected 0 < fc < 0.45 / sample_period_s";
  return nullptr;
}

Biquad::Biquad(double cutoff_hz, double sample_period_s) {
  const double k = std::tan(kPi * cutoff_hz * sample_period_s);
  const double norm = 1.0 / (1.0 + std::sqrt(2.0) * k + k * k);
  b0_ = k * k * norm;
  b1_ = 2.0 * b0_;
  b2_ = b0_;
  a1_ = 2.0 * (k * k - 1.0) * norm;
  a2_ = (1.0 - std::sqrt(2.0) * k + k * k) * norm;
}

void Biquad::settle(double x0) {
  z1_ = (1.0 - b0_) * x0;
  z2_ = (b2_ - a2_) * x0;
}

double Biquad::dc_delay_samples() const {
  // tau(0) = sum k b_k / sum b_k - sum k a_k / sum a_k, a_0 = 1.
  return (b1_ + 2.0 * b2_) / (b0_ + b1_ + b2_) - (a1_ + 2.0 * a2_) / (1.0 + a1_ + a2_);
}

CausalFilter3::CausalFilter3(const CausalFilterConfig& config)
    : config_(validate(config) == nullptr ? config : CausalFilterConfig{}) {
  const double dt = config_.sample_period_s;
  for (auto& f : pos_lp_) f = Biquad(config_.position_cutoff_hz, dt);
  for (auto& f : vel_lp_) f = Biquad(config_.velocity_cutoff_hz, dt);
  // A backward difference delays by half a sample.
  vel_delay_s_ = (pos_lp_[0].dc_delay_samples() + 0.5) * dt;
  acc_delay_s_ = vel_delay_s_ + (vel_lp_[0].dc_delay_samples() + 0.5) * dt;
  // Settling: about four low-frequency delays of the whole chain, at least a few samples.
  warmup_ = static_cast<std::int64_t>(std::ceil(4.0 * acc_delay_s_ / dt)) + 2;

  // Noise gains from the impulse response of one axis (start-up only, no allocation).
  Biquad p(config_.position_cutoff_hz, dt), v(config_.velocity_cutoff_hz, dt);
  double prev_pf = 0, prev_vf = 0, sv = 0, sa = 0;
  for (int n = 0; n < 20000; ++n) {
    const double pf = p.step(n == 0 ? 1.0 : 0.0);
    const double vel = (pf - prev_pf) / dt;
    const double vf = v.step(vel);
    const double acc = (vf - prev_vf) / dt;
    prev_pf = pf;
    prev_vf = vf;
    sv += vel * vel;
    sa += acc * acc;
  }
  vel_gain_ = std::sqrt(sv);
  acc_gain_ = std::sqrt(sa);
  reset();
}

void CausalFilter3::reset() {
  count_ = 0;
  vel_ = {};
  acc_ = {};
}

void CausalFilter3::push(const Vec3& position_m) {
  const double dt = config_.sample_period_s;
  for (std::size_t i = 0; i < 3; ++i) {
    if (count_ == 0) {
      pos_lp_[i].settle(position_m[i]);
      vel_lp_[i].settle(0.0);
      prev_pf_[i] = position_m[i];
      prev_vf_[i] = 0.0;
    }
    const double pf = pos_lp_[i].step(position_m[i]);
    vel_[i] = (pf - prev_pf_[i]) / dt;
    const double vf = vel_lp_[i].step(vel_[i]);
    acc_[i] = (vf - prev_vf_[i]) / dt;
    prev_pf_[i] = pf;
    prev_vf_[i] = vf;
  }
  if (count_ < warmup_) ++count_;
}

est::Sample CausalFilter3::sample() const {
  return {static_cast<float>(vel_[0]), static_cast<float>(vel_[1]), static_cast<float>(vel_[2]),
          static_cast<float>(acc_[0]), static_cast<float>(acc_[1]), static_cast<float>(acc_[2])};
}

}  // namespace tandem::est
