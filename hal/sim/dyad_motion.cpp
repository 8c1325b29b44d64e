#include "hal/sim/dyad_motion.hpp"

#include <algorithm>
#include <cmath>

#include "hal/sim/rng.hpp"

namespace tandem::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Peak of s'(tau) = 30 tau^2 (1 - tau)^2, at tau = 1/2: peak speed = 1.875 D / T.
constexpr double kMinJerkPeak = 1.875;
// Peak of |s''(tau)| is 10 / sqrt(3) (at tau = 1/2 -+ sqrt(3)/6): peak acceleration = 5.77 D / T^2.
constexpr double kMinJerkPeakAcc = 5.773502691896258;
// The leader's corrections accelerate its end at most this much (the planned moves ramp at 1-2).
constexpr double kMaxCorrectionAccMps2 = 2.0;
// Second-harmonic share of the gait's surge (displacement amplitude relative to the fundamental).
constexpr double kGaitHarmonic = 0.5;

constexpr std::array<std::string_view, kTaskCount> kTaskNames = {
    "lateral_left", "lateral_right", "forward",      "backward",     "rotate_ccw",  "rotate_cw",
    "hallway_left", "hallway_right", "lift_forward", "lift_lateral", "open_short", "open_long"};

// Value and first two time derivatives of one scalar; lets oscillation envelopes use the
// product rule without hand-expanding every term.
struct Jet {
  double p = 0, v = 0, a = 0;
};

Jet operator+(const Jet& f, const Jet& g) { return {f.p + g.p, f.v + g.v, f.a + g.a}; }

Jet operator*(const Jet& f, const Jet& g) {
  return {f.p * g.p, f.v * g.p + f.p * g.v, f.a * g.p + 2.0 * f.v * g.v + f.p * g.a};
}

// Third derivative of the minimum-jerk profile, for the envelope's second derivative.
double min_jerk_jerk(double tau) {
  if (tau <= 0.0 || tau >= 1.0) return 0.0;
  return 60.0 - 360.0 * tau + 360.0 * tau * tau;
}

// Integral of s over [0, u]: 2.5 u^4 - 3 u^5 + u^6 (used for the cruise ramps).
double min_jerk_integral(double u) {
  const double u4 = u * u * u * u;
  return u4 * (2.5 - 3.0 * u + u * u);
}

// Progress of a sub-movement as a fraction of its displacement, and the gait envelope
// (its speed relative to its peak, 0..1), both with time derivatives.
void progress(const SubMovement& m, double t, Jet& frac, Jet& envelope) {
  frac = {};
  envelope = {};
  const double T = m.duration_s;
  if (t <= m.t0_s) return;
  if (m.kind == SubMovement::Kind::min_jerk) {
    if (t >= m.t0_s + T) {
      frac.p = 1.0;
      return;
    }
    const double tau = (t - m.t0_s) / T;
    frac = {MinJerk::pos(tau), MinJerk::vel(tau) / T, MinJerk::acc(tau) / (T * T)};
    envelope = {MinJerk::vel(tau) / kMinJerkPeak, MinJerk::acc(tau) / (kMinJerkPeak * T),
                min_jerk_jerk(tau) / (kMinJerkPeak * T * T)};
    return;
  }
  // Cruise at unit speed scale: total length Ta + Tc (in "seconds at peak speed").
  const double Ta = T, Tc = m.cruise_s, total = Ta + Tc;
  const double dt = t - m.t0_s;
  if (dt >= 2.0 * Ta + Tc) {
    frac.p = 1.0;
    return;
  }
  if (dt < Ta) {
    const double tau = dt / Ta;
    frac = {Ta * min_jerk_integral(tau), MinJerk::pos(tau), MinJerk::vel(tau) / Ta};
    envelope = {MinJerk::pos(tau), MinJerk::vel(tau) / Ta, MinJerk::acc(tau) / (Ta * Ta)};
  } else if (dt < Ta + Tc) {
    frac = {0.5 * Ta + (dt - Ta), 1.0, 0.0};
    envelope = {1.0, 0.0, 0.0};
  } else {
    const double tau = (dt - Ta - Tc) / Ta;
    frac = {0.5 * Ta + Tc + Ta * (tau - min_jerk_integral(tau)), 1.0 - MinJerk::pos(tau),
            -MinJerk::vel(tau) / Ta};
    envelope = {1.0 - MinJerk::pos(tau), -MinJerk::vel(tau) / Ta, -MinJerk::acc(tau) / (Ta * Ta)};
  }
  frac.p /= total;
  frac.v /= total;
  frac.a /= total;
}

// Waiting time of a Poisson process with the given rate.
double exponential(Rng& r, double rate_hz) { return -std::log(1.0 - r.uniform()) / rate_hz; }

Jet sine(double amp, double freq_hz, double phase, double t) {
  const double w = 2.0 * kPi * freq_hz;
  const double s = std::sin(w * t + phase), c = std::cos(w * t + phase);
  return {amp * s, amp * w * c, -amp * w * w * s};
}

void add(TablePose& out, int dim, const Jet& j, double scale) {
  double* p[4] = {&out.x_m, &out.y_m, &out.z_m, &out.yaw_rad};
  double* v[4] = {&out.vx_mps, &out.vy_mps, &out.vz_mps, &out.yaw_rate_rps};
  double* a[4] = {&out.ax_mps2, &out.ay_mps2, &out.az_mps2, &out.yaw_acc_rps2};
  *p[dim] += scale * j.p;
  *v[dim] += scale * j.v;
  *a[dim] += scale * j.a;
}

// Builds a trial's sub-movements in time order. `cur` tracks the intended pose after every
// planned move so that headings (hallway, open-ended) follow the table.
class Planner {
 public:
  Planner(const DyadStyle& style, Follower follower, std::uint64_t seed, TrialPlan& plan)
      : s_(style), rng_(seed), plan_(plan) {
    const bool blind = follower == Follower::blindfolded;
    speed_scale_ = blind ? rng_.uniform(0.7, 0.85) : rng_.uniform(0.92, 1.05);
    error_scale_ = blind ? 1.4 : 1.0;
    pause_scale_ = blind ? 1.5 : 1.0;
    hesitation_ = std::min(0.6, s_.hesitation + (blind ? 0.25 : 0.0));
    plan_.lag_s = blind ? s_.lag_s * rng_.uniform(1.3, 1.7) + 0.05 : s_.lag_s;
  }

  Rng& rng() { return rng_; }
  double t() const { return t_; }
  double heading() const { return cur_[3]; }
  void rest(double seconds) { t_ += seconds; }

  void pause() {
    // Smooth dyads sometimes blend straight into the next move (overlap instead of a stop).
    if (rng_.chance(0.3 * s_.smoothness)) {
      t_ = overlap_from_;
      return;
    }
    t_ += pause_scale_ * s_.pause_s * rng_.uniform(0.5, 1.5);
  }

  // Move the table by (dx, dy, dz, dyaw) in the world frame, as one planned action with its
  // corrections, possible hesitation and, for long walks, a cruise phase.
  void move(std::array<double, 4> d) {
    const double dist = std::hypot(d[0], d[1], d[2]);
    if (dist > 0.3 && rng_.chance(hesitation_)) {
      // The move stalls part-way (follower unsure), then completes.
      const double f = rng_.uniform(0.3, 0.6);
      std::array<double, 4> first{}, second{};
      for (int i = 0; i < 4; ++i) {
        first[static_cast<std::size_t>(i)] = f * d[static_cast<std::size_t>(i)];
        second[static_cast<std::size_t>(i)] = (1.0 - f) * d[static_cast<std::size_t>(i)];
      }
      single_move(first);
      t_ += pause_scale_ * rng_.uniform(0.2, 0.7);
      single_move(second);
      return;
    }
    single_move(d);
  }

 private:
  void single_move(std::array<double, 4> d) {
    const double dist = std::hypot(d[0], d[1], d[2]);
    const double horiz = std::hypot(d[0], d[1]);
    const double v_peak = s_.peak_speed_mps * speed_scale_;
    const double w_peak = s_.peak_yaw_rate_rps * speed_scale_;
    SubMovement m;
    m.t0_s = t_;
    m.walking = horiz > 0.3;
    if (m.walking) {
      m.side_x = -d[1] / horiz;
      m.side_y = d[0] / horiz;
      m.phase_rad = rng_.uniform(0.0, 2.0 * kPi);
    }
    const double a_peak = rng_.uniform(1.0, 2.0);
    const double ramp_s = kMinJerkPeak * v_peak / a_peak;
    double end_s = 0;
    double path_scale = 1.0;  // main move's share of d once stop-and-go dips took theirs
    if (dist > 1.2 && dist > 1.3 * v_peak * ramp_s) {
      // Long walk: ramp up to walking speed, cruise, ramp down. Length = V (Ta + Tc).
      m.kind = SubMovement::Kind::cruise;
      m.duration_s = ramp_s;
      m.cruise_s = dist / v_peak - ramp_s;
      const double planned = ramp_s + m.cruise_s;
      const double lost = vary_speed(m, d, planned);
      // The dips lost `lost` seconds-at-speed of path; the walk cruises that much longer.
      m.cruise_s += lost;
      path_scale = (planned + lost) / planned;
      end_s = t_ + 2.0 * ramp_s + m.cruise_s;
    } else {
      m.kind = SubMovement::Kind::min_jerk;
      // Short moves are made slower than walking pace.
      const double v = v_peak * std::min(1.0, 0.45 + 0.45 * dist);
      m.duration_s = std::max({kMinJerkPeak * dist / v, kMinJerkPeak * std::abs(d[3]) / w_peak, 0.5});
      end_s = t_ + m.duration_s;
    }
    const double main_s = end_s - t_;
    // The primary movement misses its goal; overlapping corrections remove the error.
    // Aiming error grows with distance up to ~1.5 m; beyond that people steer continuously.
    const double sd = error_scale_ * (0.02 + 0.10 * (1.0 - s_.smoothness));
    const double reach = std::min(dist, 1.5);
    std::array<double, 4> err = {rng_.normal() * sd * reach, rng_.normal() * sd * reach,
                                 rng_.normal() * 0.5 * sd * std::abs(d[2]),
                                 rng_.normal() * sd * (std::abs(d[3]) + 0.1 * reach)};
    for (int i = 0; i < 4; ++i) {
      const auto u = static_cast<std::size_t>(i);
      m.delta[u] = path_scale * d[u] + err[u];
    }
    plan_.moves.push_back(m);
    double last_end = end_s;
    double start = t_ + main_s * rng_.uniform(0.55, 0.85);
    const int corrections = s_.smoothness > 0.7 ? 1 : 2;
    for (int c = 0; c < corrections; ++c) {
      SubMovement k;
      k.kind = SubMovement::Kind::min_jerk;
      k.t0_s = start;
      // Corrections are short whatever the primary move (steering while cruising included).
      k.duration_s = std::clamp(main_s * rng_.uniform(0.3, 0.5), 0.3, 1.5);
      // The last correction lands on the goal; earlier ones leave a smaller residual.
      const double keep = c + 1 == corrections ? 0.0 : rng_.uniform(-0.3, 0.3);
      for (int i = 0; i < 4; ++i) {
        const auto u = static_cast<std::size_t>(i);
        k.delta[u] = -(1.0 - keep) * err[u];
        err[u] *= keep;
      }
      plan_.moves.push_back(k);
      last_end = std::max(last_end, k.t0_s + k.duration_s);
      start = k.t0_s + k.duration_s * rng_.uniform(0.6, 0.9);
    }
    for (int i = 0; i < 4; ++i) cur_[static_cast<std::size_t>(i)] += d[static_cast<std::size_t>(i)];
    overlap_from_ = t_ + 0.8 * main_s;
    t_ = last_end;
  }

  // Speed changes and stop-and-go on a long walk `m` (displacement d over `planned` s at full
  // speed): extra cruise profiles inside its plateau, added to the plan. A speed change is a
  // pair (faster then back, or slower then back) that sums to zero displacement; a dip slows
  // to 5-40 % of walking speed for a moment. Returns the path the dips lost, in seconds at
  // walking speed (negative scale x their length), so the caller can walk that much longer.
  double vary_speed(const SubMovement& m, const std::array<double, 4>& d, double planned) {
    const double plateau_lo = m.t0_s + m.duration_s, plateau_hi = plateau_lo + m.cruise_s;
    const auto push = [&](double t0, double ramp, double hold, double q) {
      SubMovement k;
      k.kind = SubMovement::Kind::cruise;
      k.t0_s = t0;
      k.duration_s = ramp;
      k.cruise_s = hold;
      const double f = q * (ramp + hold) / planned;
      for (std::size_t i = 0; i < 4; ++i) k.delta[i] = f * d[i];
      plan_.moves.push_back(k);
      return q * (ramp + hold);
    };
    // One timeline, so a dip never stacks on a slow-down (the table would walk backwards).
    double lost = 0.0;
    const double dip_rate_hz = 0.2 + 1.5 * hesitation_, change_rate_hz = 0.5;
    const double rate_hz = dip_rate_hz + change_rate_hz;
    double t = plateau_lo + exponential(rng_, rate_hz);
    while (true) {
      if (rng_.chance(dip_rate_hz / rate_hz)) {
        const double ramp = rng_.uniform(0.4, 0.8), hold = rng_.uniform(0.2, 0.8);
        const double q = -rng_.uniform(0.6, 0.95);
        const double end = t + 2.0 * ramp + hold;
        if (end > plateau_hi) break;
        lost -= push(t, ramp, hold, q);
        t = end + exponential(rng_, rate_hz);
        continue;
      }
      const double q = s_.speed_change * rng_.uniform(0.5, 1.5) * (rng_.chance(0.5) ? 1.0 : -1.0);
      const double ramp = rng_.uniform(0.5, 1.0), hold = rng_.uniform(0.3, 1.5);
      const double back = t + 2.0 * ramp + hold + rng_.uniform(0.0, 1.5);
      // Undo exactly: the same displacement at the opposite sign over another profile of the
      // same length (ramp2 + hold2 = ramp + hold), all inside the plateau.
      const double ramp2 = std::min(rng_.uniform(0.5, 1.0), ramp + hold);
      const double hold2 = ramp + hold - ramp2;
      const double end = back + 2.0 * ramp2 + hold2;
      if (end > plateau_hi) break;
      push(t, ramp, hold, q);
      push(back, ramp2, hold2, -q);
      t = end + exponential(rng_, rate_hz);
    }
    return lost;
  }

  const DyadStyle& s_;
  Rng rng_;
  TrialPlan& plan_;
  double t_ = 0;
  double overlap_from_ = 0;
  std::array<double, 4> cur_{};
  double speed_scale_ = 1, error_scale_ = 1, pause_scale_ = 1, hesitation_ = 0;
};

// Primitive actions, expressed in the table's current heading.
void walk(Planner& p, double along_m, double side_m, double dz_m = 0.0, double dyaw = 0.0) {
  const double h = p.heading();
  p.move({along_m * std::cos(h) - side_m * std::sin(h), along_m * std::sin(h) + side_m * std::cos(h),
          dz_m, dyaw});
}

void rotate(Planner& p, double dyaw, double pivot_m) {
  // Turning in place about a point pivot_m along the table's axis: the centre swings on a
  // chord of that circle.
  const double h = p.heading();
  const double rx = -pivot_m * std::cos(h), ry = -pivot_m * std::sin(h);
  const double c = std::cos(dyaw), s = std::sin(dyaw);
  p.move({(c * rx - s * ry) - rx, (s * rx + c * ry) - ry, 0.0, dyaw});
}

void turn_corner(Planner& p, double sign) {
  Rng& r = p.rng();
  const double a = r.uniform(0.5, 0.9);
  walk(p, a, sign * a, 0.0, sign * kPi / 2.0 * r.uniform(0.9, 1.05));
}

void lift_over(Planner& p, bool lateral, double sign) {
  Rng& r = p.rng();
  const double h = r.uniform(0.15, 0.3);
  const double d = r.uniform(1.0, 2.0);
  p.move({0, 0, h, 0});  // lift in place before stepping over
  if (lateral) walk(p, 0.0, sign * d);
  else walk(p, d, 0.0);
  p.move({0, 0, -h, 0});
}

void random_primitive(Planner& p) {
  Rng& r = p.rng();
  const double sign = r.chance(0.5) ? 1.0 : -1.0;
  switch (r.uniform_int(0, 5)) {
    case 0: walk(p, 0.0, sign * r.uniform(0.5, 1.8)); break;
    case 1: walk(p, r.uniform(0.8, 3.5), 0.0); break;
    case 2: walk(p, -r.uniform(0.5, 2.0), 0.0); break;
    case 3: rotate(p, sign * r.uniform(kPi / 6.0, kPi / 1.5), r.uniform(-0.3, 0.3)); break;
    case 4: turn_corner(p, sign); break;
    default: lift_over(p, r.chance(0.5), sign); break;
  }
}

// Corrective sub-movements at random times over the whole trial (a Poisson stream), as when
// two people keep re-adjusting a shared load: each is a short minimum-jerk move that removes
// part of the error accumulated so far plus a new random part, so the table does not drift.
// Their size grows with walking speed (mostly horizontal; small at rest). None runs in the
// first 0.5 s or near the end, so trials still start and end at rest.
void add_corrections(TrialPlan& plan, double scale, bool follower_only, Rng& r) {
  const DyadStyle& s = plan.style;
  const TrialPlan primary = plan;  // speed of the planned moves alone, not of the corrections
  std::array<double, 4> offset{};
  const double last_end_s = plan.duration_s - plan.lag_s - 0.6;
  double t = 0.5 + exponential(r, s.correction_rate_hz);
  while (true) {
    SubMovement k;
    k.follower_only = follower_only;
    k.t0_s = t;
    // Durations and sizes (style.correction_m) are calibrated on real motion (v5, `tandem-lab
    // stats`): 0.35-1.3 s puts the correction power in 0.5-4 Hz where real hand-moved objects and
    // a walking pelvis have it. v4's 0.85-1.85 s were chosen to make a predictor's target come
    // true and left almost no power above 1 Hz (docs/results.md, "Motion model v5").
    k.duration_s = r.uniform(0.35, 1.3);
    if (t + k.duration_s > last_end_s) break;
    const TablePose q = leader_at(primary, t + 0.5 * k.duration_s);
    const double speed = std::hypot(q.vx_mps, q.vy_mps, q.vz_mps);
    const double sd = scale * s.correction_m * (0.2 + 0.8 * std::min(1.0, speed / 0.3));
    // Carrying corrections are mostly horizontal: a person barely re-levels a board.
    const std::array<double, 4> noise = {sd * r.normal(), sd * r.normal(), 0.2 * sd * r.normal(),
                                         0.5 * sd * r.normal()};
    for (std::size_t i = 0; i < 4; ++i) k.delta[i] = -0.5 * offset[i] + noise[i];
    // The leader steers smoothly: a large correction of its end takes longer, so that its peak
    // acceleration (10 / sqrt(3) D / T^2 for a minimum-jerk move) stays within the planned moves'
    // 1-2 m/s^2 ramps and the base's limit when the robot follows it (closed loop). The follower's
    // corrections are what the real recordings' 1-8 Hz power calibrates: applied to them the cap
    // stretched most of them and the table lost that power again (v5 probe: 2-4 Hz share 0.0029).
    if (!follower_only) {
      const double size_m = std::hypot(k.delta[0], k.delta[1], k.delta[2]);
      k.duration_s = std::max(k.duration_s, std::sqrt(kMinJerkPeakAcc * size_m / kMaxCorrectionAccMps2));
    }
    if (t + k.duration_s > last_end_s) break;
    for (std::size_t i = 0; i < 4; ++i) offset[i] += k.delta[i];
    plan.moves.push_back(k);
    t += exponential(r, s.correction_rate_hz);
  }
  // Whatever is left over is put right during the final rest.
  SubMovement k;
  k.follower_only = follower_only;
  k.t0_s = std::max(0.5, last_end_s - 0.4);
  k.duration_s = 0.6;
  for (std::size_t i = 0; i < 4; ++i) k.delta[i] = -offset[i];
  plan.moves.push_back(k);
}

}  // namespace

double MinJerk::pos(double tau) {
  if (tau <= 0.0) return 0.0;
  if (tau >= 1.0) return 1.0;
  const double t3 = tau * tau * tau;
  return t3 * (10.0 - 15.0 * tau + 6.0 * tau * tau);
}
double MinJerk::vel(double tau) {
  if (tau <= 0.0 || tau >= 1.0) return 0.0;
  const double u = tau * (1.0 - tau);
  return 30.0 * u * u;
}
double MinJerk::acc(double tau) {
  if (tau <= 0.0 || tau >= 1.0) return 0.0;
  return 60.0 * tau - 180.0 * tau * tau + 120.0 * tau * tau * tau;
}

std::string_view task_name(Task t) { return kTaskNames[static_cast<std::size_t>(t)]; }
std::string_view follower_name(Follower f) {
  return f == Follower::sighted ? "sighted" : "blindfolded";
}
std::string task_names() {
  std::string names;
  for (std::size_t i = 0; i < kTaskNames.size(); ++i)
    names += (i ? ", " : "") + std::string(kTaskNames[i]);
  return names;
}

bool parse_task(std::string_view name, Task& out) {
  for (std::size_t i = 0; i < kTaskNames.size(); ++i) {
    if (kTaskNames[i] == name) {
      out = static_cast<Task>(i);
      return true;
    }
  }
  return false;
}
bool parse_follower(std::string_view name, Follower& out) {
  if (name == "sighted") out = Follower::sighted;
  else if (name == "blindfolded") out = Follower::blindfolded;
  else return false;
  return true;
}

DyadStyle sample_style(std::uint64_t seed, int dyad) {
  Rng r(Rng::mix(seed, 0x5157'0000ULL + static_cast<std::uint64_t>(dyad)));
  DyadStyle s;
  s.peak_speed_mps = r.uniform(0.3, 1.2);
  s.peak_yaw_rate_rps = r.uniform(0.5, 1.2);
  s.smoothness = r.uniform(0.3, 0.95);
  s.lag_s = r.uniform(0.15, 0.30);
  // Step frequency 1.75-2.05 Hz. Sway 1-2.5 cm at the hands (a walking pelvis sways 2-4 cm) and
  // corrections of N(0, 8-18 cm) while walking: calibrated on the real recordings' band shares
  // and constant-velocity error growth (v5); bounce stays small (the arms hold the table level).
  s.gait_freq_hz = r.uniform(1.75, 2.05);
  s.sway_m = r.uniform(0.01, 0.025);
  s.bounce_m = r.uniform(0.002, 0.004);
  s.surge_m = r.uniform(0.002, 0.005);
  s.tremor_m = r.uniform(0.00002, 0.00006);
  s.pause_s = r.uniform(0.3, 1.0);
  s.hesitation = r.uniform(0.05, 0.25);
  s.correction_m = r.uniform(0.08, 0.18);
  s.correction_rate_hz = r.uniform(1.0, 2.0);
  s.speed_change = r.uniform(0.15, 0.35);
  return s;
}

TrialPlan plan_trial(Task task, const DyadStyle& style, Follower follower, std::uint64_t seed) {
  TrialPlan plan;
  plan.task = task;
  plan.follower = follower;
  plan.style = style;
  Planner p(style, follower, seed, plan);
  Rng& r = p.rng();
  plan.start = {r.uniform(-1.0, 1.0), r.uniform(-1.0, 1.0), r.uniform(0.70, 0.80),
                r.uniform(-0.1, 0.1)};
  for (std::size_t k = 0; k < 3; ++k) {
    plan.tremor_freq_hz[k] = r.uniform(8.0, 12.0);
    for (std::size_t a = 0; a < 3; ++a) plan.tremor_phase_rad[a][k] = r.uniform(0.0, 2.0 * kPi);
  }
  // open_long must outlast open_short: with one shared time budget both stopped on time before
  // their move count and came out identical.
  const double target_s = task == Task::open_long ? r.uniform(26.0, 34.0) : r.uniform(11.0, 17.0);
  p.rest(r.uniform(1.0, 2.0));
  const double pivot_m = r.uniform(-0.3, 0.3);
  const double turn_sign = task == Task::hallway_right ? -1.0 : 1.0;
  int step = 0;
  const int open_moves = task == Task::open_short ? r.uniform_int(3, 4) : r.uniform_int(6, 8);
  while (p.t() < target_s - 2.0) {
    switch (task) {
      case Task::lateral_left: walk(p, r.normal(0.0, 0.05), r.uniform(0.5, 1.8)); break;
      case Task::lateral_right: walk(p, r.normal(0.0, 0.05), -r.uniform(0.5, 1.8)); break;
      case Task::forward: walk(p, r.uniform(1.0, 4.0), r.normal(0.0, 0.05)); break;
      case Task::backward: walk(p, -r.uniform(0.8, 3.0), r.normal(0.0, 0.05)); break;
      case Task::rotate_ccw: rotate(p, r.uniform(kPi / 3.0, kPi), pivot_m); break;
      case Task::rotate_cw: rotate(p, -r.uniform(kPi / 3.0, kPi), pivot_m); break;
      case Task::hallway_left:
      case Task::hallway_right:
        // Straight stretches with a corner between; turns alternate after the first so the
        // path zig-zags down a corridor instead of circling.
        if (step % 2 == 0) walk(p, r.uniform(1.5, 3.5), 0.0);
        else turn_corner(p, (step / 2) % 2 == 0 ? turn_sign : -turn_sign);
        break;
      case Task::lift_forward: lift_over(p, false, 1.0); break;
      case Task::lift_lateral: lift_over(p, true, r.chance(0.5) ? 1.0 : -1.0); break;
      case Task::open_short:
      case Task::open_long: random_primitive(p); break;
    }
    ++step;
    if ((task == Task::open_short || task == Task::open_long) && step >= open_moves) break;
    p.pause();
  }
  p.rest(r.uniform(1.0, 2.0));
  plan.duration_s = p.t();
  plan.follower_phase_rad = r.uniform(0.0, 2.0 * kPi);
  // Both people correct, but the leader knows the goal and steers smoothly (small corrections):
  // most of the table's unpredictability comes from the follower, which cannot see the plan, and
  // a blindfolded follower feels its way with larger corrections still. (At the follower's size,
  // the leader's corrections alone demand > 3 m/s^2 of a robot following at 0.25 m of gripper
  // travel: the closed-loop simulation, where the robot is the follower, measured that.)
  add_corrections(plan, 0.3, false, r);
  add_corrections(plan, follower == Follower::blindfolded ? 1.6 : 1.15, true, r);
  return plan;
}

namespace {

// One end of the table: the planned path at t_s plus that person's gait and tremor, whose
// phases are shifted by phase_rad (0 for the leader).
TablePose end_at(const TrialPlan& plan, double t_s, double phase_rad, bool follower) {
  TablePose out;
  out.x_m = plan.start[0];
  out.y_m = plan.start[1];
  out.z_m = plan.start[2];
  out.yaw_rad = plan.start[3];
  const DyadStyle& s = plan.style;
  for (const SubMovement& m : plan.moves) {
    if (t_s <= m.t0_s || (m.follower_only && !follower)) continue;
    Jet frac, env;
    progress(m, t_s, frac, env);
    for (int d = 0; d < 4; ++d) add(out, d, frac, m.delta[static_cast<std::size_t>(d)]);
    if (m.walking && env.p > 0.0) {
      const double ph = m.phase_rad + phase_rad;
      const Jet sway = env * sine(s.sway_m, 0.5 * s.gait_freq_hz, ph, t_s);
      add(out, 0, sway, m.side_x);
      add(out, 1, sway, m.side_y);
      add(out, 2, env * sine(s.bounce_m, s.gait_freq_hz, 2.0 * ph, t_s), 1.0);
      // Speed rises and falls with every step, along the walking direction (side rotated -90).
      // Steps are not sinusoids (heel strike): a second harmonic puts gait power at 3.5-4 Hz.
      const Jet surge = env * (sine(s.surge_m, s.gait_freq_hz, ph + 1.0, t_s) +
                               sine(kGaitHarmonic * s.surge_m, 2.0 * s.gait_freq_hz, 2.0 * ph + 0.5, t_s));
      add(out, 0, surge, m.side_y);
      add(out, 1, surge, -m.side_x);
    }
  }
  const double amp = s.tremor_m / std::sqrt(3.0);
  for (int a = 0; a < 3; ++a) {
    for (std::size_t k = 0; k < 3; ++k) {
      const double ph = plan.tremor_phase_rad[static_cast<std::size_t>(a)][k] + static_cast<double>(k + 1) * phase_rad;
      add(out, a, sine(amp, plan.tremor_freq_hz[k], ph, t_s), 1.0);
    }
  }
  return out;
}

}  // namespace

TablePose leader_at(const TrialPlan& plan, double t_s) { return end_at(plan, t_s, 0.0, false); }

TablePose follower_at(const TrialPlan& plan, double t_s) {
  return end_at(plan, t_s - plan.lag_s, plan.follower_phase_rad, true);
}

TablePose pose_at(const TrialPlan& plan, double t_s) {
  const TablePose a = leader_at(plan, t_s);
  const TablePose b = follower_at(plan, t_s);
  static constexpr double TablePose::*kFields[] = {
      &TablePose::x_m,     &TablePose::y_m,     &TablePose::z_m,     &TablePose::yaw_rad,
      &TablePose::vx_mps,  &TablePose::vy_mps,  &TablePose::vz_mps,  &TablePose::yaw_rate_rps,
      &TablePose::ax_mps2, &TablePose::ay_mps2, &TablePose::az_mps2, &TablePose::yaw_acc_rps2};
  TablePose c;
  for (auto f : kFields) c.*f = 0.5 * (a.*f + b.*f);
  return c;
}

}  // namespace tandem::sim
