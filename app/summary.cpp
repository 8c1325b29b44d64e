#include "app/summary.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>

namespace tandem::app {

namespace {

std::string quoted(const std::string& s);

std::string device(const RunSummary::WatchdogDevice& d) {
  if (d.path.empty()) return "null";
  return "{\"path\": " + quoted(d.path) + ", \"identity\": " + quoted(d.identity) +
         ", \"timeout_s\": " + std::to_string(d.timeout_s) +
         ", \"feeds\": " + std::to_string(d.feeds) +
         ", \"withheld\": " + std::to_string(d.withheld) + "}";
}

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += ch;
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

// JSON has no NaN/inf; a non-finite metric is written as null rather than producing bad JSON.
std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string num(const std::optional<double>& v, const char* none = "null") {
  return v ? num(*v) : none;
}

std::string timing(const TimingSummary& t) {
  return "{\"min\": " + num(t.min_us) + ", \"median\": " + num(t.median_us) +
         ", \"p99\": " + num(t.p99_us) + ", \"max\": " + num(t.max_us) + "}";
}

std::string list(const std::vector<std::string>& v) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + quoted(v[i]);
  return out + "]";
}

std::string guard(const RunSummary::Guard& g) {
  if (!g.enabled) return "null";
  return "{\"fallback_fraction\": " + num(g.fallback_fraction) +
         ", \"const_vel_fraction\": " + num(g.const_vel_fraction) +
         ", \"mean_weight\": " + num(g.mean_weight) +
         ", \"risk_limited_fraction\": " + num(g.risk_limited_fraction) +
         ", \"net_mse_mps2\": " + num(g.net_mse_mps2) +
         ", \"const_vel_mse_mps2\": " + num(g.const_vel_mse_mps2) +
         ", \"guarded_mse_mps2\": " + num(g.guarded_mse_mps2) +
         ", \"scored_steps\": " + std::to_string(g.scored_steps) + "}";
}

std::string tank(const RunSummary::Tank& t) {
  return "{\"enabled\": " + std::string(t.enabled ? "true" : "false") +
         ", \"energy_j\": " + num(t.energy_j) + ", \"delivered_j\": " + num(t.delivered_j) +
         ", \"absorbed_j\": " + num(t.absorbed_j) + ", \"unlimited_j\": " + num(t.unlimited_j) +
         ", \"limited_ticks\": " + std::to_string(t.limited_ticks) + "}";
}

std::string saturation(const RunSummary::FixedSaturation& f) {
  if (!f.fixed) return "null";
  return "{\"input\": " + std::to_string(f.input) + ", \"hidden\": [" + std::to_string(f.hidden[0]) + ", " +
         std::to_string(f.hidden[1]) + ", " + std::to_string(f.hidden[2]) + "], \"output\": " +
         std::to_string(f.output) + "}";
}

}  // namespace

std::string to_json(const RunSummary& s) {
  std::ostringstream o;
  o << "{\n"
    << "  \"backend\": " << quoted(s.backend) << ",\n"
    << "  \"task\": " << quoted(s.task) << ",\n"
    << "  \"leader_trial\": " << (s.leader_trial.empty() ? "null" : quoted(s.leader_trial)) << ",\n"
    << "  \"mode\": " << quoted(s.mode) << ",\n"
    << "  \"seed\": " << s.seed << ",\n"
    << "  \"sim_time_s\": " << num(s.sim_time_s) << ",\n"
    << "  \"ticks\": " << s.ticks << ",\n"
    << "  \"overruns\": " << s.overruns << ",\n"
    << "  \"skipped_periods\": " << s.skipped_periods << ",\n"
    << "  \"watchdog_trips\": " << s.watchdog_trips << ",\n"
    << "  \"watchdog_stop\": {\"rounds\": " << s.watchdog_stop_rounds
    << ", \"failed_frames\": " << s.watchdog_stop_failed_frames << ", \"trip_phase\": "
    << (s.watchdog_trip_phase.empty() ? "null" : quoted(s.watchdog_trip_phase))
    << ", \"wakeups\": " << s.watchdog_wakeups << "},\n"
    << "  \"watchdog_device\": " << device(s.watchdog_device) << ",\n"
    << "  \"tick_compute_us\": " << timing(s.tick_compute_us) << ",\n"
    << "  \"wakeup_latency_us\": " << timing(s.wakeup_latency_us) << ",\n"
    << "  \"safety_state\": " << quoted(s.safety_state) << ",\n"
    << "  \"max_grip_span_change_m\": " << num(s.max_grip_span_change_m) << ",\n"
    << "  \"faults\": " << list(s.faults) << ",\n"
    << "  \"faults_cleared\": " << list(s.faults_cleared) << ",\n"
    << "  \"operator\": {\"input\": " << quoted(s.operator_input.input)
    << ", \"arms\": " << s.operator_input.arms << ", \"disarms\": " << s.operator_input.disarms
    << ", \"resets\": " << s.operator_input.resets << ", \"estops\": " << s.operator_input.estops
    << ", \"refused\": " << s.operator_input.refused << "},\n"
    << "  \"rms_interaction_force_n\": " << num(s.rms_interaction_force_n) << ",\n"
    << "  \"peak_interaction_force_n\": " << num(s.peak_interaction_force_n) << ",\n"
    << "  \"rms_planar_force_n\": " << num(s.rms_planar_force_n) << ",\n"
    << "  \"human_work_j\": " << num(s.human_work_j) << ",\n"
    << "  \"human_positive_work_j\": " << num(s.human_positive_work_j) << ",\n"
    << "  \"human_vertical_force_mean_n\": " << num(s.human_vertical_force_mean_n) << ",\n"
    << "  \"lag_s\": " << num(s.lag_s) << ",\n"
    << "  \"lag_correlation\": " << num(s.lag_correlation) << ",\n"
    << "  \"base_jerk_rms_mps3\": " << num(s.base_jerk_rms_mps3) << ",\n"
    << "  \"time_to_complete_s\": " << num(s.time_to_complete_s) << ",\n"
    << "  \"rms_base_velocity_error_mps\": " << num(s.rms_base_velocity_error_mps) << ",\n"
    << "  \"prediction_mse_mps2\": " << num(s.prediction_mse_mps2) << ",\n"
    << "  \"predictions_scored\": " << s.predictions_scored << ",\n"
    << "  \"guard\": " << guard(s.guard) << ",\n"
    << "  \"tank\": " << tank(s.tank) << ",\n"
    << "  \"fixed_point_saturation\": " << saturation(s.fixed_saturation) << ",\n"
    << "  \"running_ticks\": " << s.running_ticks << ",\n"
    << "  \"intent_ticks\": " << s.intent_ticks << ",\n"
    << "  \"log_rows\": " << s.log_rows << ",\n"
    << "  \"log_rows_dropped\": " << s.log_rows_dropped << ",\n"
    << "  \"hal_write_failures\": " << s.hal_write_failures << ",\n"
    << "  \"realtime_applied\": " << list(s.realtime_applied) << ",\n"
    << "  \"realtime_failed\": " << list(s.realtime_failed) << ",\n"
    << "  \"goal_error_m\": " << (s.have_goal ? num(s.goal_error_m) : "null") << ",\n"
    << "  \"stopped_by_signal\": " << (s.stopped_by_signal ? "true" : "false") << "\n"
    << "}\n";
  return o.str();
}

std::string to_text(const RunSummary& s) {
  std::ostringstream o;
  o << "== tandem run: backend " << s.backend << ", task " << s.task << ", mode " << s.mode
    << ", seed " << s.seed << "\n";
  if (!s.leader_trial.empty()) o << "  leader: recorded trial " << s.leader_trial << "\n";
  o << "  ticks " << s.ticks << " (" << num(s.sim_time_s) << " s), overruns " << s.overruns
    << ", watchdog trips " << s.watchdog_trips << "\n"
    << "  tick compute us: median " << num(s.tick_compute_us.median_us) << ", p99 "
    << num(s.tick_compute_us.p99_us) << ", max " << num(s.tick_compute_us.max_us) << "\n"
    << "  wake-up latency us: median " << num(s.wakeup_latency_us.median_us) << ", p99 "
    << num(s.wakeup_latency_us.p99_us) << ", max " << num(s.wakeup_latency_us.max_us) << "\n"
    << "  safety: " << s.safety_state << ", faults:";
  if (s.faults.empty()) o << " none";
  for (const auto& f : s.faults) o << " " << f;
  o << "\n  rms interaction force " << num(s.rms_interaction_force_n)
    << " N, rms base velocity error " << num(s.rms_base_velocity_error_mps)
    << " m/s, prediction mse " << num(s.prediction_mse_mps2) << " (m/s)^2 over "
    << s.predictions_scored << " predictions\n"
    << "  interaction: peak force " << num(s.peak_interaction_force_n)
    << " N, rms planar (net horizontal) force " << num(s.rms_planar_force_n) << " N";
  if (s.human_work_j) {
    o << ", human work " << num(s.human_work_j) << " J (positive " << num(s.human_positive_work_j)
      << " J), human vertical force mean " << num(s.human_vertical_force_mean_n) << " N, lag "
      << num(s.lag_s, "n/a") << " s (r " << num(s.lag_correlation, "n/a") << "), base jerk rms "
      << num(s.base_jerk_rms_mps3, "n/a") << " m/s^3, time to complete "
      << (s.time_to_complete_s ? num(*s.time_to_complete_s) + " s" : "not settled");
  }
  o << "\n";
  if (s.fixed_saturation.fixed) {
    const auto& f = s.fixed_saturation;
    o << "  fixed-point clamps: input " << f.input << ", hidden " << f.hidden[0] << "/" << f.hidden[1] << "/"
      << f.hidden[2] << ", output " << f.output << "\n";
  }
  if (s.guard.enabled) {
    o << "  guard: fallback on " << num(100.0 * s.guard.fallback_fraction)
      << " %, constant velocity on " << num(100.0 * s.guard.const_vel_fraction)
      << " % of predicting ticks, mean weight " << num(s.guard.mean_weight)
      << " (cut by the risk budget on " << num(100.0 * s.guard.risk_limited_fraction)
      << " %), mse network " << num(s.guard.net_mse_mps2) << " / const vel "
      << num(s.guard.const_vel_mse_mps2) << " / guarded " << num(s.guard.guarded_mse_mps2)
      << " (m/s)^2\n";
  }
  o << "  intent feed-forward on " << s.intent_ticks << " of " << s.running_ticks
    << " running ticks; energy tank " << (s.tank.enabled ? "on" : "off") << ": delivered "
    << num(s.tank.delivered_j) << " J of " << num(s.tank.unlimited_j) << " J asked, absorbed "
    << num(s.tank.absorbed_j) << " J, cut on " << s.tank.limited_ticks << " ticks\n"
    << "  log rows " << s.log_rows << ", dropped " << s.log_rows_dropped << "\n";
  if (s.have_goal) o << "  goal error " << num(s.goal_error_m) << " m\n";
  return o.str();
}

std::string write_text_file(const std::string& path, const std::string& text) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return path + ": cannot open for writing: " + std::strerror(errno);
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  const bool closed = std::fclose(f) == 0;
  if (!ok || !closed) return path + ": write failed";
  return "";
}

}  // namespace tandem::app
