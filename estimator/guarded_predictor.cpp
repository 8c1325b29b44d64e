#include "estimator/guarded_predictor.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "estimator/horizon.hpp"

namespace tandem::est {
namespace {

constexpr std::size_t kSteps = static_cast<std::size_t>(kHorizon);
// A push of a sudden burst counts for at most this many pushes of typical error (see push()).
constexpr double kMaxPushWeight = 10.0;

std::string out_of_range(const char* field, const char* want, double got) {
  std::ostringstream s;
  s << field << ": expected " << want << ", got " << got;
  return s.str();
}

}  // namespace

std::string validate(const GuardConfig& c) {
  // Below ~10 samples an exponential mean of squared errors is mostly noise, and the blend
  // weights with it; beyond 10 minutes the guard would answer a change far too late to matter.
  if (!(c.time_constant_s >= 0.05 && c.time_constant_s <= 600.0))
    return out_of_range("time_constant_s", "a number in [0.05, 600]", c.time_constant_s);
  if (!(c.margin >= 0.0 && c.margin <= 1.0)) return out_of_range("margin", "a number in [0, 1]", c.margin);
  if (!(c.alarm_budget_s >= 0.0 && c.alarm_budget_s <= 10.0))
    return out_of_range("alarm_budget_s", "a number in [0, 10]", c.alarm_budget_s);
  if (!(c.min_gain >= 0.0 && c.min_gain <= 1.0)) return out_of_range("min_gain", "a number in [0, 1]", c.min_gain);
  if (!(c.min_evidence_s >= 0.0 && c.min_evidence_s <= 600.0))
    return out_of_range("min_evidence_s", "a number in [0, 600]", c.min_evidence_s);
  if (!(c.risk_allowance >= 0.0 && c.risk_allowance <= 1.0))
    return out_of_range("risk_allowance", "a number in [0, 1]", c.risk_allowance);
  if (!(c.risk_sigmas >= 0.0 && c.risk_sigmas <= 100.0))
    return out_of_range("risk_sigmas", "a number in [0, 100]", c.risk_sigmas);
  return "";
}

GuardedPredictor::GuardedPredictor(std::unique_ptr<Predictor> inner, const GuardConfig& config)
    : inner_(std::move(inner)),
      config_(config),
      decay_(std::exp(-kSamplePeriodS / config.time_constant_s)),
      budget_pushes_(config.alarm_budget_s / kSamplePeriodS),
      min_evidence_items_(
          static_cast<std::uint64_t>(std::llround(config.min_evidence_s / kSamplePeriodS)) *
          kSteps),
      pending_(std::make_unique<std::array<Pending, kHorizon>>()) {}

void GuardedPredictor::reset() {
  inner_->reset();
  for (Pending& p : *pending_) {
    p.made_at = 0;
    p.risk_left = 0;
  }
  stats_ = Stats{};
  last_ = Sample{};
  pushes_ = 0;
  fallback_ = false;
  state_.mean_weight = 0;
  state_.fallback = false;
  state_.risk_scale = 1;
  state_.recent_net_mse = state_.recent_const_vel_mse = state_.recent_guarded_mse = 0;
}

int GuardedPredictor::speed_bin(const Sample& x) {
  double v2 = 0;
  for (std::size_t c = 0; c < 3; ++c) v2 += static_cast<double>(x[c]) * static_cast<double>(x[c]);
  if (!(v2 >= 1e-4)) return 0;  // below 1 cm/s, or not finite
  if (v2 < 1e-2) return 1;
  return v2 < 1.0 ? 2 : 3;
}

float GuardedPredictor::weight(int h) const {
  const auto i = static_cast<std::size_t>(std::clamp(h, 0, kHorizon - 1));
  const Regime& r = stats_.regime[static_cast<std::size_t>(speed_bin(last_))];
  if (r.scored_items < min_evidence_items_ || !(r.net_sq[i] > 0.0)) return 0.0f;
  return static_cast<float>(std::clamp(r.cross[i] / r.net_sq[i], 0.0, 1.0));
}

void GuardedPredictor::push(const Sample& x) {
  inner_->push(x);
  last_ = x;
  ++pushes_;
  const double d = decay_;
  for (Regime& r : stats_.regime) {
    for (std::size_t i = 0; i < kSteps; ++i) {
      r.cross[i] *= d;
      r.net_sq[i] *= d;
      r.held_sq[i] *= d;
      r.count[i] *= d;
    }
    r.blend_level *= d;
    r.held_level *= d;
  }
  if (!std::isfinite(x[0]) || !std::isfinite(x[1]) || !std::isfinite(x[2])) return;

  double s_net = 0, s_held = 0, s_blend = 0, s_out = 0;
  std::uint64_t items = 0;
  // This push's terms per regime: the step of each scored prediction is unique (k = h + 1), so
  // one row per step holds them, tagged with the regime the prediction was made in.
  std::array<double, kHorizon> cross_now{}, net_sq_now{}, blend_now{}, held_now{};
  std::array<int, kHorizon> bin_now{};
  bin_now.fill(-1);  // -1: step not scored by this push
  for (std::uint64_t k = 1; k <= kSteps && k < pushes_; ++k) {
    Pending& e = (*pending_)[(pushes_ - k) % kSteps];
    if (e.made_at != pushes_ - k || static_cast<std::uint64_t>(e.rows) < k) continue;
    const std::size_t h = k - 1;
    e.risk_left =
        k == static_cast<std::uint64_t>(e.rows) ? 0.0 : std::max(e.risk_left - e.risk[h], 0.0);
    const auto& n = e.net[h];
    if (!std::isfinite(n[0]) || !std::isfinite(n[1]) || !std::isfinite(n[2])) continue;
    if (!std::isfinite(e.held[0]) || !std::isfinite(e.held[1]) || !std::isfinite(e.held[2]))
      continue;
    const double w = static_cast<double>(e.w[h]), ow = static_cast<double>(e.out_w[h]);
    double cross = 0, net_sq = 0, held_se = 0, net_se = 0, blend_se = 0, out_se = 0;
    for (std::size_t c = 0; c < 3; ++c) {
      const double dy = static_cast<double>(x[c]) - static_cast<double>(e.held[c]);
      const double dn = static_cast<double>(n[c]) - static_cast<double>(e.held[c]);
      cross += dy * dn;
      net_sq += dn * dn;
      held_se += dy * dy;
      net_se += (dy - dn) * (dy - dn);
      blend_se += (dy - w * dn) * (dy - w * dn);
      out_se += (dy - ow * dn) * (dy - ow * dn);
    }
    cross_now[h] = cross;
    net_sq_now[h] = net_sq;
    blend_now[h] = blend_se;
    held_now[h] = held_se;
    bin_now[h] = e.bin;
    s_net += net_se;
    s_held += held_se;
    s_blend += blend_se;
    s_out += out_se;
    ++items;
  }
  if (items == 0) return;

  Stats& s = stats_;
  const double held_before = s.held, net_before = s.net, pushes_before = s.pushes;
  s.net = d * s.net + s_net;
  s.held = d * s.held + s_held;
  s.blend = d * s.blend + s_blend;
  s.out = d * s.out + s_out;
  s.pushes = d * s.pushes + 1.0;
  s.items = d * s.items + static_cast<double>(items);
  s.earned += s_held - s_out;
  s.held_total += s_held;
  // The weights' statistics and the gate's record count each push by 1 / the recent error level
  // (both predictors' mean per push before this one), and no push for more than kMaxPushWeight
  // typical ones: a weighted least squares in which a second of slow motion counts as much as a
  // second of fast motion. Unweighted, a sudden burst of fast motion (100x the squared errors)
  // rewrites w and the record within a few pushes from the burst's first instants, just when they
  // say least about its rest (panda-comanip r6: 1.39x constant velocity unweighted).
  const double level = (held_before + net_before) / std::max(pushes_before, 1e-300);
  const double here = s_held + s_net;
  double inv_level = level > 0.0 ? 1.0 / level : 0.0;
  if (here > 0.0 && (level <= 0.0 || here * inv_level > kMaxPushWeight)) inv_level = kMaxPushWeight / here;
  for (std::size_t i = 0; i < kSteps; ++i) {
    if (bin_now[i] < 0) continue;
    Regime& r = s.regime[static_cast<std::size_t>(bin_now[i])];
    r.cross[i] += cross_now[i] * inv_level;
    r.net_sq[i] += net_sq_now[i] * inv_level;
    r.blend_level += blend_now[i] * inv_level;
    r.held_level += held_now[i] * inv_level;
    r.held_sq[i] += held_now[i];
    r.count[i] += 1.0;
    ++r.scored_items;
  }
  for (Regime& r : s.regime) r.gate = r.blend_level < (1.0 - config_.min_gain) * r.held_level;
  // The CUSUM follows the blend, not the output, so it keeps measuring during a fallback and
  // the fallback ends only once the blend has paid back its whole excess.
  const double budget = budget_pushes_ * s.held / s.pushes;
  s.cusum = std::clamp(s.cusum + s_blend - (1.0 + config_.margin) * s_held, 0.0, 2.0 * budget);
  if (!fallback_ && s.cusum > budget) fallback_ = true;
  else if (fallback_ && s.cusum <= 0.0) fallback_ = false;

  state_.fallback = fallback_;
  const double per = 1.0 / (3.0 * s.items);
  state_.recent_net_mse = s.net * per;
  state_.recent_const_vel_mse = s.held * per;
  state_.recent_guarded_mse = s.out * per;
  state_.total_net_se += s_net;
  state_.total_const_vel_se += s_held;
  state_.total_guarded_se += s_out;
  state_.scored_steps += items;
}

void GuardedPredictor::predict(int horizon, Prediction& out) {
  inner_->predict(horizon, out);
  const int steps = clamp_horizon(horizon);
  const int rows = std::min(steps, kHorizon);
  Pending& e = (*pending_)[pushes_ % kSteps];
  e.made_at = pushes_;
  e.rows = rows;
  e.bin = speed_bin(last_);
  e.risk_left = 0;  // a prediction made again at the same push replaces the earlier one
  const Regime& regime = stats_.regime[static_cast<std::size_t>(e.bin)];
  const bool off = fallback_ || !regime.gate;
  for (std::size_t c = 0; c < 3; ++c) e.held[c] = last_[c];
  // The budget's worst case for scale s on the deviations u_h: s^2 a + s b.
  double a = 0, b = 0;
  std::array<double, kHorizon> dev_sq{}, dev_bound{};
  for (int h = 0; h < rows; ++h) {
    const auto i = static_cast<std::size_t>(h);
    const float w = weight(h);
    e.net[i] = {out[i][0], out[i][1], out[i][2]};
    e.w[i] = w;
    const double use = off ? 0.0 : static_cast<double>(w);
    double u2 = 0;
    for (std::size_t c = 0; c < 3; ++c) {
      const double u = use * (static_cast<double>(out[i][c]) - static_cast<double>(last_[c]));
      u2 += u * u;
    }
    if (!std::isfinite(u2)) u2 = 0;  // not scored, and passed on as it is (see the class comment)
    const double held_rms =
        regime.count[i] > 0.0 ? std::sqrt(regime.held_sq[i] / regime.count[i]) : 0.0;
    dev_sq[i] = u2;
    dev_bound[i] = 2.0 * std::sqrt(u2) * config_.risk_sigmas * held_rms;
    a += dev_sq[i];
    b += dev_bound[i];
  }
  double committed = 0;
  for (const Pending& p : *pending_)
    if (&p != &e && p.made_at != 0 && p.made_at + static_cast<std::uint64_t>(p.rows) > pushes_)
      committed += p.risk_left;
  // Written so that a NaN anywhere closes the budget (constant velocity) instead of opening it.
  double available = stats_.earned + config_.risk_allowance * stats_.held_total - committed;
  if (!(available > 0.0)) available = 0.0;
  double scale = 1.0;
  if (!(a + b <= available)) {
    // The positive root of a s^2 + b s = available, in the form without cancellation.
    scale = available > 0.0 ? 2.0 * available / (b + std::sqrt(b * b + 4.0 * a * available)) : 0.0;
    if (!(scale >= 0.0)) scale = 0.0;
    scale = std::min(scale, 1.0);
  }
  double weight_sum = 0;
  for (int h = 0; h < steps; ++h) {
    const auto i = static_cast<std::size_t>(h);
    auto& row = out[i];
    const double w = static_cast<double>(h < rows ? e.w[i] : weight(h));
    const float use = off ? 0.0f : static_cast<float>(scale * w);
    if (h < rows) {
      e.out_w[i] = use;
      e.risk[i] = scale * scale * dev_sq[i] + scale * dev_bound[i];
      e.risk_left += e.risk[i];
      weight_sum += static_cast<double>(use);
    }
    for (std::size_t c = 0; c < 3; ++c) row[c] = last_[c] + use * (row[c] - last_[c]);
    for (std::size_t c = 3; c < static_cast<std::size_t>(kChannels); ++c) row[c] = use * row[c];
  }
  state_.mean_weight = static_cast<float>(weight_sum / rows);
  state_.risk_scale = static_cast<float>(scale);
  ++state_.predictions;
  if (fallback_) ++state_.fallback_predictions;
  if (weight_sum == 0.0) ++state_.held_predictions;
  if (!off && scale < 1.0) ++state_.risk_limited_predictions;
  state_.weight_sum += static_cast<double>(state_.mean_weight);
}

}  // namespace tandem::est
