#pragma once
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "app/histogram.hpp"

namespace tandem::app {

// What a run reports at the end (stdout and --summary-json).
struct RunSummary {
  std::string backend;
  std::string task;
  std::string leader_trial;  // sim: the recorded trial the leader followed; "" = the task's plan
  std::string mode;
  std::uint64_t seed = 0;
  double sim_time_s = 0;
  std::uint64_t ticks = 0;
  std::uint64_t overruns = 0;
  std::uint64_t skipped_periods = 0;
  std::uint64_t watchdog_trips = 0;
  int watchdog_stop_rounds = 0;         // stop rounds sent after the trip
  int watchdog_stop_failed_frames = 0;  // of their frames, not sent
  std::string watchdog_trip_phase;      // startup, loop or shutdown; "" = no trip
  std::uint64_t watchdog_wakeups = 0;   // how often its thread woke (it sleeps to deadlines)
  struct WatchdogDevice {
    std::string path;  // "" = not used
    std::string identity;
    int timeout_s = 0;
    std::uint64_t feeds = 0, withheld = 0;
  } watchdog_device;
  TimingSummary tick_compute_us;
  TimingSummary wakeup_latency_us;
  std::string safety_state;
  double max_grip_span_change_m = 0;  // the safety monitor's rigid-table check, largest seen
  std::vector<std::string> faults;  // "name" or "name[index]=value @tick"
  std::vector<std::string> faults_cleared;  // latched earlier, cleared by an operator reset
  struct Operator {
    std::string input;  // scripted | socket
    std::uint64_t arms = 0, disarms = 0, resets = 0, estops = 0, refused = 0;
  } operator_input;
  double rms_interaction_force_n = 0;
  double peak_interaction_force_n = 0;
  double rms_planar_force_n = 0;  // net horizontal force of the grippers on the table
  // From the simulator's ground truth (app/interaction_metrics.hpp); unset on the real robot, and
  // time_to_complete_s also when the table did not end the run within the goal tolerances.
  std::optional<double> human_work_j, human_positive_work_j, human_vertical_force_mean_n;
  std::optional<double> lag_s, lag_correlation;
  std::optional<double> base_jerk_rms_mps3;
  std::optional<double> time_to_complete_s;
  double rms_base_velocity_error_mps = 0;
  double prediction_mse_mps2 = 0;
  std::uint64_t predictions_scored = 0;
  // The run-time guard (model.guard), over the whole run; MSEs per scored step and axis, h 1..50.
  struct Guard {
    bool enabled = false;
    double fallback_fraction = 0;  // of the predicting ticks
    // Ticks on pure constant velocity (fallback, gate, start-up, budget at 0).
    double const_vel_fraction = 0;
    double mean_weight = 0;        // 0 = constant velocity, 1 = the network
    double risk_limited_fraction = 0;  // of the predicting ticks: deviation cut by the risk budget
    double net_mse_mps2 = 0, const_vel_mse_mps2 = 0, guarded_mse_mps2 = 0;
    std::uint64_t scored_steps = 0;
  } guard;
  // The energy tank of the intent term (control.tank) over the run: what the intent term
  // delivered to the person, what the robot absorbed, what the term asked for, ticks it was cut.
  struct Tank {
    bool enabled = false;
    double energy_j = 0, delivered_j = 0, absorbed_j = 0, unlimited_j = 0;
    std::uint64_t limited_ticks = 0;
  } tank;
  // Clamps of the fixed-point network (model.predictor fixed) since its last reset: inputs,
  // hidden layers 1-3, outputs. Not zero means the run left the network's quantisation range.
  struct FixedSaturation {
    bool fixed = false;
    std::uint64_t input = 0, output = 0;
    std::array<std::uint64_t, 3> hidden{};
  } fixed_saturation;
  std::uint64_t intent_ticks = 0;
  std::uint64_t running_ticks = 0;
  std::uint64_t log_rows = 0;
  std::uint64_t log_rows_dropped = 0;
  std::uint64_t hal_write_failures = 0;
  std::vector<std::string> realtime_applied;
  std::vector<std::string> realtime_failed;
  // Simulation only: how far the table ended from the task's goal.
  bool have_goal = false;
  double goal_error_m = 0;
  bool stopped_by_signal = false;
};

std::string to_json(const RunSummary& s);
std::string to_text(const RunSummary& s);  // the human-readable final summary
// "" on success, else "<path>: <why>".
std::string write_text_file(const std::string& path, const std::string& text);

}  // namespace tandem::app
