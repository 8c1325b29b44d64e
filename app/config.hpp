#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace tandem::app {

// Everything the firmware process reads from its YAML file. Defaults here are the documented
// values a key takes when it is absent; presence of an unknown key is always an error.
enum class Backend : std::uint8_t { sim, socketcan };
enum class RealtimePolicy : std::uint8_t { off, best_effort, required };
enum class ControlMode : std::uint8_t { follow, intent };
enum class OnRingFull : std::uint8_t { drop, wait };
enum class PredictorKind : std::uint8_t { float_mlp, fixed_mlp, constant_velocity, poly8 };

const char* to_string(Backend b);
const char* to_string(RealtimePolicy p);
const char* to_string(ControlMode m);
const char* to_string(OnRingFull f);
const char* to_string(PredictorKind k);

struct LoopConfig {
  std::int64_t period_ns = 5'000'000;
  RealtimePolicy realtime = RealtimePolicy::off;
  int sched_fifo_priority = 0;   // 0 = leave the scheduling policy alone
  bool lock_memory = false;      // mlockall(MCL_CURRENT | MCL_FUTURE)
  int cpu = -1;                  // -1 = no affinity
  int prefault_stack_kib = 0;    // touch this much stack before the loop starts
  // A tick that makes the loop skip more than this many whole periods is a fault (the control
  // law's dt assumption no longer holds); fewer are counted and tolerated.
  int max_skipped_periods = 2;
};

struct WatchdogConfig {
  bool enabled = true;
  int missed_periods = 3;                       // real-time runs: trip after this many periods
  std::int64_t poll_period_ns = 1'000'000;      // how often the watchdog thread looks
  std::int64_t lockstep_timeout_ns = 2'000'000'000;  // lockstep runs: wall time without a tick
};

struct TelemetryConfig {
  std::string log_path;  // empty = no CSV log
  int ring_rows = 16384;  // power of two
  // `wait` exists only for lockstep simulation, where a waiting loop costs no real time and
  // keeps logs complete (and therefore hashable); real-time runs must drop.
  OnRingFull on_full = OnRingFull::drop;
  double status_period_s = 1.0;  // live status line period (wall time); 0 = off
};

struct SimConfig {
  std::uint64_t seed = 1;
  std::string task = "straight";
  double duration_s = 20.0;
  std::int64_t substep_ns = 1'000'000;
};

struct CanConfig {
  std::string interface = "vcan0";   // socketcan backend only
  std::vector<int> node_ids = {1, 2, 3, 4};  // front-left, front-right, rear-left, rear-right
  int heartbeat_consumer_ms = 100;  // drives stop if the master's heartbeat stops this long
};

struct ModelConfig {
  std::string path;  // .tdm file; empty = the built-in reference model
  PredictorKind predictor = PredictorKind::float_mlp;
};

struct ControlConfig {
  ControlMode mode = ControlMode::follow;
  double base_gain_per_s = 2.0;          // base velocity per metre of gripper displacement
  double base_max_speed_mps = 0.8;
  double base_max_accel_mps2 = 1.5;
  double base_max_yaw_rate_radps = 0.8;
  double joint_stiffness_nm_per_rad = 30.0;
  double joint_damping_nms_per_rad = 4.0;
  double feedforward_gain = 1.0;       // intent mode
  int feedforward_horizon_steps = 20;  // which predicted step (1..50) feeds forward
  double max_prediction_disagreement_mps = 0.5;  // fallback to follow beyond this
};

struct SafetyConfig {
  double max_base_speed_mps = 1.0;
  double max_base_accel_mps2 = 3.0;
  double max_joint_velocity_radps = 2.0;
  double max_effort_nm = 50.0;
  double max_interaction_force_n = 80.0;
  std::int64_t max_sensor_age_ns = 20'000'000;
  double safe_stop_ramp_s = 0.5;
  double max_predicted_speed_mps = 3.0;
};

struct Config {
  std::string source;  // file name the config came from (for messages)
  Backend backend = Backend::sim;
  LoopConfig loop;
  WatchdogConfig watchdog;
  TelemetryConfig telemetry;
  SimConfig sim;
  CanConfig can;
  ModelConfig model;
  ControlConfig control;
  SafetyConfig safety;
};

struct ConfigResult {
  Config config;
  std::vector<std::string> errors;  // each: "FILE:LINE: 'key.path': expected ..., got ..."
  bool ok() const { return errors.empty(); }
};

ConfigResult load_config_file(const std::string& path);
// `name` stands in for the file name in messages.
ConfigResult load_config_string(const std::string& text, const std::string& name);

// Checks that span several keys (also re-run after command-line overrides).
void validate_cross_fields(const Config& c, std::vector<std::string>& errors);

}  // namespace tandem::app
