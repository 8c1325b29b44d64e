#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "control/controller.hpp"
#include "control/safety_monitor.hpp"
#include "control/state_estimator.hpp"
#include "estimator/guarded_predictor.hpp"
#include "hal/canopen/cia301.hpp"
#include "hal/canopen/cia402.hpp"
#include "hal/canopen/joint_drive.hpp"

namespace tandem::app {

using ctrl::ControlMode;

// Everything the firmware process reads from its YAML file. Defaults here are the documented
// values a key takes when it is absent; presence of an unknown key is always an error.
enum class Backend : std::uint8_t { sim, socketcan };
enum class RealtimePolicy : std::uint8_t { off, best_effort, required };
enum class OnRingFull : std::uint8_t { drop, wait };
// oracle: simulation only, the leader's true future intent (an upper bound for any predictor).
enum class PredictorKind : std::uint8_t { float_mlp, fixed_mlp, constant_velocity, poly8, oracle };

const char* to_string(Backend b);
const char* to_string(RealtimePolicy p);
const char* to_string(OnRingFull f);
const char* to_string(PredictorKind k);

struct LoopConfig {
  std::int64_t period_ns = 5'000'000;
  RealtimePolicy realtime = RealtimePolicy::off;
  int sched_fifo_priority = 0;   // 0 = leave the scheduling policy alone
  bool lock_memory = false;      // mlockall(MCL_CURRENT | MCL_FUTURE)
  int cpu = -1;                  // -1 = no affinity
  int prefault_stack_kib = 0;    // touch this much stack before the loop starts
  bool flush_denormals = false;  // FTZ/DAZ on the loop thread (with realtime != off)
  // Real-time runs: wake this long before each deadline and read the predictor's weights into
  // the cache (0 = off; docs/timing.md measures what it buys).
  int warm_up_us = 0;
  // A late tick up to this long after the previous one is bridged by the estimator (samples
  // interpolated); a longer gap restarts its filter and the predictor's window.
  int max_bridged_gap_ms = 50;
};

struct WatchdogConfig {
  bool enabled = true;
  int missed_periods = 3;                            // real-time runs: trip after this many periods
  std::int64_t lockstep_timeout_ns = 2'000'000'000;  // lockstep runs: wall time without a tick
  std::int64_t stop_retry_ns = 1'000'000;            // after a trip: between rounds of stop frames
  // The blocking phases around the loop: CAN boot-up and SDO configuration (with their retries),
  // and the drives' disable and NMT stop at the end.
  std::int64_t startup_timeout_ns = 30'000'000'000;
  std::int64_t shutdown_timeout_ns = 5'000'000'000;
  // The Linux watchdog device ("" = none): the machine resets device_timeout_s after the process
  // stops feeding it (app/watchdog_device.hpp).
  std::string device;
  int device_timeout_s = 5;
};

struct TelemetryConfig {
  std::string log_path;  // empty = no CSV log
  int ring_rows = 16384;  // power of two
  // `wait` exists only for lockstep simulation, where a waiting loop costs no real time and
  // keeps logs complete (and therefore hashable); real-time runs must drop.
  OnRingFull on_full = OnRingFull::drop;
  double status_period_s = 1.0;  // live status line period (wall time); 0 = off
};

inline constexpr double kDurationPlan = -1.0;  // sim.duration_s: plan

struct SimConfig {
  std::uint64_t seed = 1;
  std::string task = "forward";
  // Seconds of loop time; 0 = until SIGINT/SIGTERM (every backend); kDurationPlan = the
  // simulated task's whole plan plus 1 s to settle (backend sim only).
  double duration_s = 20.0;
  std::int64_t substep_ns = 1'000'000;
  // A recorded trial (tools/data/FORMAT.md) the simulated leader follows instead of `task`'s
  // dyad-motion plan; "" = the plan. Read and checked when the backend starts.
  std::string leader_trial;
};

// What each drive does when the controller's heartbeat stops: written to every drive at
// start-up and read back (hal/canopen/master.hpp), never left to the drive's defaults.
struct MasterLossReaction {
  int missed_heartbeats = 10;  // the drives' consumer time is master_heartbeat_ms x this
  canopen::AbortConnection abort_connection = canopen::AbortConnection::fault_signal;  // 0x6007
  canopen::CommErrorBehaviour comm_error = canopen::CommErrorBehaviour::no_change;     // 0x1029:01
};

struct CanConfig {
  std::string interface = "vcan0";   // socketcan backend only
  std::vector<int> node_ids = {1, 2, 3, 4};  // front-left, front-right, rear-left, rear-right
  int master_heartbeat_ms = 10;  // the controller's heartbeat period (sent from the loop)
  MasterLossReaction master_loss_reaction;
  // Not a key: master_heartbeat_ms x master_loss_reaction.missed_heartbeats (sync_shared_fields).
  // Each drive's 0x1016:01 time, and on the socketcan backend also how long the controller
  // waits for a drive's own heartbeat.
  int heartbeat_consumer_ms = 100;
  // The bit rate the interface runs at (set with `ip link ... bitrate`, not by the firmware;
  // one of CiA 301's rates): what the bus load check (check-config, start-up) divides by.
  int bitrate_kbps = 1000;
  // How long the master waits for each SDO answer at start-up (then retries twice): a drive on
  // a slow stack (an interpreted one under emulation) may need more than the default.
  int sdo_timeout_ms = 50;
};

// The arms' joints on the socketcan backend. simulated: simulated arms inside the firmware
// process, holding the grasp pose (bench tests of the wheel bus; the sim backend always
// simulates them). can: every joint a CiA 402 drive (hal/canopen/canopen_arm_joints.hpp), in
// cyclic synchronous torque (the impedance law and gravity compensation computed here) or
// position (the drive's own gains), one bus per arm; both arms may share one interface if its
// load allows (check-config computes every bus's load and refuses one above 70 %).
enum class ArmsSource : std::uint8_t { simulated, can };
struct ArmBusConfig {
  std::string interface;
  std::vector<int> node_ids;                              // s0 s1 e0 e1 w0 w1 w2
  std::array<double, 7> polarity{{1, 1, 1, 1, 1, 1, 1}};  // per joint +1 or -1 (a drive counting
                                                          // against the URDF's axis)
};
struct ArmsConfig {
  ArmsSource source = ArmsSource::simulated;
  canopen::JointMode mode = canopen::JointMode::torque;
  int bitrate_kbps = 1000;  // of the arm buses (as can.bitrate_kbps for the wheel bus)
  // Every joint's encoder (0x608F) and gear (0x6091); the rated torque comes from 0x6076.
  double increments_per_rev = 4096.0;
  double gear_ratio = 100.0;
  int max_torque_per_mille = 1000;  // 0x6072, written and read back
  std::array<ArmBusConfig, 2> bus{
      ArmBusConfig{"can1", {11, 12, 13, 14, 15, 16, 17}, {{1, 1, 1, 1, 1, 1, 1}}},
      ArmBusConfig{"can2", {21, 22, 23, 24, 25, 26, 27}, {{1, 1, 1, 1, 1, 1, 1}}}};
};

// socketcan backend only: a scripted external push on both simulated grippers, standing in for
// the human on the table (nothing else moves the simulated arms there, so follow mode would
// command zero wheel speed). Default off (zero force); the HIL's nominal scenario enables it.
// The force ramps linearly from 0 to force_n over ramp_s from start_s, holds, and ramps back to
// 0 ending at stop_s; times are seconds after the backend started the drives.
struct HilPushConfig {
  std::array<double, 3> force_n{0.0, 0.0, 0.0};  // on each gripper, URDF base frame (x forward)
  double start_s = 0.0;
  double stop_s = 0.0;
  double ramp_s = 0.0;
  bool enabled() const { return force_n[0] != 0.0 || force_n[1] != 0.0 || force_n[2] != 0.0; }
};

// Who arms the robot (hal/operator_input.hpp). scripted: the simulated operator, who presses
// arm once the robot is ready from arm_at_s on (simulation backend only: on real drives a run
// must never arm itself); socket: `tandem ctl` over a Unix domain socket. A file without
// operator.input gets scripted with backend sim and socket otherwise.
enum class OperatorKind : std::uint8_t { scripted, socket };
struct OperatorConfig {
  OperatorKind input = OperatorKind::scripted;
  double arm_at_s = 0.0;
  double disarm_at_s = 0.0;  // scripted; 0 = never
  std::string socket_path = "/run/tandem/ctl.sock";
  std::string socket_group;  // "" = the process's own group
  // The operator's panel on the wheel bus (hal/canopen/input_node.hpp: e-stop, enable, arm,
  // reset, disarm), next to the socket; 0 = none. Socketcan backend only.
  int panel_node_id = 0;
  int panel_timeout_ms = 200;  // its heartbeat and TPDO1 (50 ms each) older than this: lost
};
const char* to_string(OperatorKind k);

struct ModelConfig {
  std::string path;  // .tdm file; empty = the built-in reference model
  PredictorKind predictor = PredictorKind::float_mlp;
  // model.guard: the network is blended with / falls back to constant velocity at run time
  // (estimator/guarded_predictor.hpp); not applied to constant_velocity itself.
  est::GuardConfig guard;
};

struct Config {
  std::string source;  // file name the config came from (for messages)
  Backend backend = Backend::sim;
  LoopConfig loop;
  WatchdogConfig watchdog;
  TelemetryConfig telemetry;
  SimConfig sim;
  CanConfig can;
  ArmsConfig arms;
  ModelConfig model;
  HilPushConfig hil_push;
  OperatorConfig operator_input;
  // The control modules' own configs, filled from the `robot`, `control` and `safety` sections
  // (period and geometry are shared so they cannot disagree between modules).
  ctrl::StateEstimatorConfig estimator;
  ctrl::ControllerConfig control;
  ctrl::SafetyConfig safety;
};

struct ConfigResult {
  Config config;
  std::vector<std::string> errors;  // each: "FILE:LINE: 'key.path': expected ..., got ..."
  bool ok() const { return errors.empty(); }
};

ConfigResult load_config_file(const std::string& path);
// `name` stands in for the file name in messages.
ConfigResult load_config_string(const std::string& text, const std::string& name);

// Copies the loop period and the base geometry into every module config that needs them.
void sync_shared_fields(Config& c);
// Checks that span several keys (also re-run after command-line overrides).
void validate_cross_fields(const Config& c, std::vector<std::string>& errors);

}  // namespace tandem::app
