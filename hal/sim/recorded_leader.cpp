#include "hal/sim/recorded_leader.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "estimator/causal_filter.hpp"

namespace tandem::sim {
namespace {

bool positive(double v) { return std::isfinite(v) && v > 0.0; }

// Zero-phase low-pass of one axis: odd-reflection padding, Butterworth-2 forward, then
// backward, each pass started from its padded end at rest.
std::vector<double> filtfilt(const std::vector<double>& x, double cutoff_hz, double dt_s) {
  const std::size_t n = x.size();
  const std::size_t pad = std::min<std::size_t>(n - 1, static_cast<std::size_t>(std::lround(1.0 / dt_s)));
  std::vector<double> ext;
  ext.reserve(n + 2 * pad);
  for (std::size_t j = pad; j >= 1; --j) ext.push_back(2.0 * x.front() - x[j]);
  ext.insert(ext.end(), x.begin(), x.end());
  for (std::size_t j = 1; j <= pad; ++j) ext.push_back(2.0 * x.back() - x[n - 1 - j]);
  est::Biquad f(cutoff_hz, dt_s);
  f.settle(ext.front());
  for (double& v : ext) v = f.step(v);
  est::Biquad b(cutoff_hz, dt_s);
  b.settle(ext.back());
  for (std::size_t i = ext.size(); i-- > 0;) ext[i] = b.step(ext[i]);
  return {ext.begin() + static_cast<std::ptrdiff_t>(pad),
          ext.begin() + static_cast<std::ptrdiff_t>(pad + n)};
}

// Run time -> recording time: tau and its first two time derivatives.
struct Warp {
  double tau, rate, drate;
};

// Integral of the minimum-jerk profile, u clamped to [0, 1]: S(1) = 1/2.
double min_jerk_integral(double u) {
  u = std::clamp(u, 0.0, 1.0);
  const double u4 = u * u * u * u;
  return u4 * (2.5 - 3.0 * u + u * u);
}

// u: run time since the hold ended; rec_s: length of the recording; T: the ramp time.
Warp warp(double u, double rec_s, double T) {
  if (u <= 0.0) return {0.0, 0.0, 0.0};
  if (u < T) return {T * min_jerk_integral(u / T), MinJerk::pos(u / T), MinJerk::vel(u / T) / T};
  if (u <= rec_s) return {u - 0.5 * T, 1.0, 0.0};
  if (u < rec_s + T) {
    const double q = (rec_s + T - u) / T;
    return {rec_s - T * min_jerk_integral(q), MinJerk::pos(q), -MinJerk::vel(q) / T};
  }
  return {rec_s, 0.0, 0.0};
}

}  // namespace

const char* validate(const RecordedLeaderConfig& c) {
  if (!positive(c.sample_period_s)) return "recorded_leader.sample_period_s: expected > 0";
  if (!positive(c.smoothing_cutoff_hz) || c.smoothing_cutoff_hz >= 0.5 / c.sample_period_s) {
    return "recorded_leader.smoothing_cutoff_hz: expected 0 < value < the Nyquist frequency";
  }
  if (!(std::isfinite(c.hold_s) && c.hold_s >= 0.0)) return "recorded_leader.hold_s: expected >= 0";
  if (!positive(c.blend_s)) return "recorded_leader.blend_s: expected > 0";
  if (!(std::isfinite(c.min_duration_s) && c.min_duration_s >= c.blend_s)) {
    return "recorded_leader.min_duration_s: expected >= blend_s (ramp in and out must not overlap)";
  }
  return nullptr;
}

std::optional<RecordedLeader> RecordedLeader::make(const std::vector<Vec3>& positions_m,
                                                   const RecordedLeaderConfig& config,
                                                   std::string& error) {
  if (const char* e = validate(config)) {
    error = e;
    return std::nullopt;
  }
  const double dt = config.sample_period_s;
  const double rec_s = positions_m.empty() ? 0.0 : static_cast<double>(positions_m.size() - 1) * dt;
  if (positions_m.size() < 3 || rec_s + 1e-9 < config.min_duration_s) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "recording of %.3f s is too short, expected at least %.3f s",
                  rec_s, config.min_duration_s);
    error = buf;
    return std::nullopt;
  }
  RecordedLeader r;
  r.config_ = config;
  const std::size_t n = positions_m.size();
  std::array<std::vector<double>, 3> s;
  for (std::size_t k = 0; k < 3; ++k) {
    std::vector<double> axis(n);
    for (std::size_t i = 0; i < n; ++i) axis[i] = positions_m[i][k];
    s[k] = filtfilt(axis, config.smoothing_cutoff_hz, dt);
  }
  // Smoothed path s, s', s'' on the recording's grid (central differences).
  std::vector<Vec3> sp(n), sv(n), sa(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t lo = i > 0 ? i - 1 : i, hi = i + 1 < n ? i + 1 : i;
    for (std::size_t k = 0; k < 3; ++k) {
      const std::vector<double>& p = s[k];
      sp[i][k] = p[i];
      sv[i][k] = (p[hi] - p[lo]) / (static_cast<double>(hi - lo) * dt);
      sa[i][k] = (i > 0 && i + 1 < n) ? (p[i + 1] - 2.0 * p[i] + p[i - 1]) / (dt * dt) : 0.0;
    }
  }
  r.first_ = sp.front();
  r.last_ = sp.back();
  // The run's grid: hold, then the warped recording; sampled between recording samples by cubic
  // Hermite (position, with s' as slopes) and linearly (s', s'').
  const double hold_s = std::round(config.hold_s / dt) * dt;
  const double run_s = hold_s + rec_s + config.blend_s;
  const auto m = static_cast<std::size_t>(std::ceil(run_s / dt - 1e-9)) + 1;
  r.pos_.resize(m);
  r.vel_.resize(m);
  r.acc_.resize(m);
  for (std::size_t g = 0; g < m; ++g) {
    const Warp w = warp(static_cast<double>(g) * dt - hold_s, rec_s, config.blend_s);
    const double x = std::min(w.tau / dt, static_cast<double>(n - 1));
    const auto i = std::min(static_cast<std::size_t>(x), n - 2);
    const double f = x - static_cast<double>(i);
    const double f2 = f * f, f3 = f2 * f;
    const double h00 = 2 * f3 - 3 * f2 + 1, h10 = f3 - 2 * f2 + f, h01 = -2 * f3 + 3 * f2, h11 = f3 - f2;
    for (std::size_t k = 0; k < 3; ++k) {
      const double p = h00 * sp[i][k] + h10 * dt * sv[i][k] + h01 * sp[i + 1][k] + h11 * dt * sv[i + 1][k];
      const double v = sv[i][k] + f * (sv[i + 1][k] - sv[i][k]);
      const double a = sa[i][k] + f * (sa[i + 1][k] - sa[i][k]);
      r.pos_[g][k] = p;
      r.vel_[g][k] = v * w.rate;
      r.acc_[g][k] = a * w.rate * w.rate + v * w.drate;
    }
  }
  r.plan_.duration_s = static_cast<double>(m - 1) * dt;
  r.plan_.start = {r.first_[0], r.first_[1], r.first_[2], 0.0};
  return r;
}

TablePose RecordedLeader::at(double t_s) const {
  const double u = t_s / config_.sample_period_s;
  const std::size_t last = pos_.size() - 1;
  std::size_t g = 0;
  double f = 0.0;
  if (u >= static_cast<double>(last)) {
    g = last;
  } else if (u > 0.0) {
    g = static_cast<std::size_t>(u);
    f = u - static_cast<double>(g);
  }
  const std::size_t g1 = g < last ? g + 1 : g;
  const auto lerp = [&](const std::vector<Vec3>& a, std::size_t k) {
    return a[g][k] + f * (a[g1][k] - a[g][k]);
  };
  TablePose p;
  p.x_m = lerp(pos_, 0);
  p.y_m = lerp(pos_, 1);
  p.z_m = lerp(pos_, 2);
  p.vx_mps = lerp(vel_, 0);
  p.vy_mps = lerp(vel_, 1);
  p.vz_mps = lerp(vel_, 2);
  p.ax_mps2 = lerp(acc_, 0);
  p.ay_mps2 = lerp(acc_, 1);
  p.az_mps2 = lerp(acc_, 2);
  return p;
}

}  // namespace tandem::sim
