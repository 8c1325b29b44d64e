#include "app/interaction_metrics.hpp"

#include <algorithm>
#include <cmath>

namespace tandem::app {

namespace {

bool finite(const InteractionTruth& t) {
  for (double v : {t.elapsed_s, t.human_power_w, t.human_force_z_n, t.intent_vx_mps,
                   t.intent_vy_mps, t.robot_vx_mps, t.robot_vy_mps, t.base_vx_mps, t.base_vy_mps,
                   t.goal_error_m, t.goal_yaw_error_rad}) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

}  // namespace

void InteractionMetrics::add_force(double force_n) {
  if (force_n > peak_force_n_) peak_force_n_ = force_n;  // a NaN never compares greater
}

void InteractionMetrics::add_truth(const InteractionTruth& t) {
  if (!finite(t)) {
    break_chain();
    return;
  }
  ++truth_samples_;
  work_j_ += t.human_power_w * period_s_;
  positive_work_j_ += std::max(t.human_power_w, 0.0) * period_s_;
  human_force_z_sum_n_ += t.human_force_z_n;
  add_lag_pairs({t.intent_vx_mps, t.intent_vy_mps}, {t.robot_vx_mps, t.robot_vy_mps});
  add_jerk({t.base_vx_mps, t.base_vy_mps});
  const bool inside =
      t.goal_error_m <= kGoalToleranceM && t.goal_yaw_error_rad <= kGoalToleranceRad;
  if (inside && !inside_goal_) inside_since_s_ = t.elapsed_s;
  inside_goal_ = inside;
}

void InteractionMetrics::break_chain() {
  filled_ = 0;
  base_filled_ = 0;
}

void InteractionMetrics::add_lag_pairs(Planar u, Planar r) {
  head_ = (head_ + 1) % kRing;
  const auto at = static_cast<std::size_t>(head_);
  intent_[at] = intent_[at + kRing] = u;
  robot_[at] = robot_[at + kRing] = r;
  filled_ = std::min(filled_ + 1, kRing);
  // u_then[-k], r_then[-k]: the samples k ticks ago (k = 0 is this one).
  const Planar* u_then = &intent_[at + kRing];
  const Planar* r_then = &robot_[at + kRing];
  const double uu = u.x * u.x + u.y * u.y;
  const double rr = r.x * r.x + r.y * r.y;
  for (int k = 0; k < filled_; ++k) {  // the robot now against the intent k ticks ago: late by k
    const Planar& a = u_then[-k];
    const std::size_t i = lag_index(k);
    dot_[i] += a.x * r.x + a.y * r.y;
    intent_sq_[i] += a.x * a.x + a.y * a.y;
    robot_sq_[i] += rr;
  }
  for (int k = 1; k < filled_; ++k) {  // the intent now against the robot k ticks ago: early
    const Planar& b = r_then[-k];
    const std::size_t i = lag_index(-k);
    dot_[i] += u.x * b.x + u.y * b.y;
    intent_sq_[i] += uu;
    robot_sq_[i] += b.x * b.x + b.y * b.y;
  }
}

void InteractionMetrics::add_jerk(Planar v) {
  if (base_filled_ == 2) {
    const double dt2 = period_s_ * period_s_;
    const double jx = (v.x - 2.0 * base_prev_[0].x + base_prev_[1].x) / dt2;
    const double jy = (v.y - 2.0 * base_prev_[0].y + base_prev_[1].y) / dt2;
    jerk_sq_sum_ += jx * jx + jy * jy;
    ++jerk_samples_;
  }
  base_prev_[1] = base_prev_[0];
  base_prev_[0] = v;
  base_filled_ = std::min(base_filled_ + 1, 2);
}

std::optional<double> InteractionMetrics::human_work_j() const {
  if (truth_samples_ == 0) return std::nullopt;
  return work_j_;
}

std::optional<double> InteractionMetrics::human_positive_work_j() const {
  if (truth_samples_ == 0) return std::nullopt;
  return positive_work_j_;
}

std::optional<double> InteractionMetrics::human_vertical_force_mean_n() const {
  if (truth_samples_ == 0) return std::nullopt;
  return human_force_z_sum_n_ / static_cast<double>(truth_samples_);
}

std::optional<InteractionMetrics::Lag> InteractionMetrics::lag() const {
  std::optional<Lag> best;
  for (int lag = -kMaxLagTicks; lag <= kMaxLagTicks; ++lag) {
    const std::size_t i = lag_index(lag);
    const double norm = std::sqrt(intent_sq_[i] * robot_sq_[i]);
    if (!(norm > 0.0)) continue;  // no pairs, or one side never moved
    const double rho = dot_[i] / norm;
    if (!best || rho > best->correlation) best = Lag{lag * period_s_, rho};
  }
  return best;
}

std::optional<double> InteractionMetrics::base_jerk_rms_mps3() const {
  if (jerk_samples_ == 0) return std::nullopt;
  return std::sqrt(jerk_sq_sum_ / static_cast<double>(jerk_samples_));
}

std::optional<double> InteractionMetrics::time_to_complete_s() const {
  if (!inside_goal_) return std::nullopt;
  return std::max(inside_since_s_, 0.0);
}

}  // namespace tandem::app
