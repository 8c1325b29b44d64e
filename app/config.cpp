#include "app/config.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <sstream>

#include "app/arm_config.hpp"
#include "app/backend_registry.hpp"
#include "app/canopen_config.hpp"
#include "app/config_reader.hpp"

namespace tandem::app {

const char* to_string(Backend b) { return b == Backend::sim ? "sim" : "socketcan"; }
const char* to_string(RealtimePolicy p) {
  switch (p) {
    case RealtimePolicy::off: return "off";
    case RealtimePolicy::best_effort: return "best_effort";
    case RealtimePolicy::required: return "required";
  }
  return "unknown";
}
const char* to_string(OnRingFull f) { return f == OnRingFull::drop ? "drop" : "wait"; }
const char* to_string(OperatorKind k) {
  return k == OperatorKind::scripted ? "scripted" : "socket";
}
const char* to_string(PredictorKind k) {
  switch (k) {
    case PredictorKind::float_mlp: return "float";
    case PredictorKind::fixed_mlp: return "fixed";
    case PredictorKind::constant_velocity: return "constant_velocity";
    case PredictorKind::poly8: return "poly8";
    case PredictorKind::oracle:
      return "oracle";
  }
  return "unknown";
}

namespace {

using config_detail::MapReader;

void read_config(const YAML::Node& root, const std::string& file, Config& c,
                 std::vector<std::string>& errors) {
  MapReader top(root, "", file, errors);
  top.choice("backend", c.backend, {{"sim", Backend::sim}, {"socketcan", Backend::socketcan}});
  {
    MapReader r = top.section("loop");
    std::int64_t period_us = c.loop.period_ns / 1000;
    r.integer("period_us", period_us, 500, 100'000);
    c.loop.period_ns = period_us * 1000;
    r.choice("realtime", c.loop.realtime,
             {{"off", RealtimePolicy::off},
              {"best_effort", RealtimePolicy::best_effort},
              {"required", RealtimePolicy::required}});
    r.integer("sched_fifo_priority", c.loop.sched_fifo_priority, 0, 99);
    r.boolean("lock_memory", c.loop.lock_memory);
    r.integer("cpu", c.loop.cpu, -1, 1023);
    r.integer("prefault_stack_kib", c.loop.prefault_stack_kib, 0, 65536);
    r.integer("max_bridged_gap_ms", c.loop.max_bridged_gap_ms, 1, 1000);
    r.boolean("flush_denormals", c.loop.flush_denormals);
    r.integer("warm_up_us", c.loop.warm_up_us, 0, 2000);
    r.finish();
  }
  {
    MapReader r = top.section("watchdog");
    r.boolean("enabled", c.watchdog.enabled);
    r.integer("missed_periods", c.watchdog.missed_periods, 1, 1000);
    std::int64_t retry_us = c.watchdog.stop_retry_ns / 1000;
    r.integer("stop_retry_us", retry_us, 100, 1'000'000);
    c.watchdog.stop_retry_ns = retry_us * 1000;
    const auto millis = [&r](const char* key, std::int64_t& ns, std::int64_t lo, std::int64_t hi) {
      std::int64_t ms = ns / 1'000'000;
      r.integer(key, ms, lo, hi);
      ns = ms * 1'000'000;
    };
    millis("lockstep_timeout_ms", c.watchdog.lockstep_timeout_ns, 10, 600'000);
    millis("startup_timeout_ms", c.watchdog.startup_timeout_ns, 100, 600'000);
    millis("shutdown_timeout_ms", c.watchdog.shutdown_timeout_ns, 100, 600'000);
    r.string("device", c.watchdog.device);
    r.integer("device_timeout_s", c.watchdog.device_timeout_s, 1, 3600);
    r.finish();
  }
  {
    MapReader r = top.section("telemetry");
    r.string("log", c.telemetry.log_path);
    r.integer("ring_rows", c.telemetry.ring_rows, 16, 1 << 22);
    r.choice("on_full", c.telemetry.on_full, {{"drop", OnRingFull::drop}, {"wait", OnRingFull::wait}});
    r.number("status_period_s", c.telemetry.status_period_s, 0.0, 3600.0);
    r.finish();
  }
  {
    MapReader r = top.section("sim");
    r.unsigned64("seed", c.sim.seed);
    r.string("task", c.sim.task);
    r.duration("duration_s", c.sim.duration_s);
    std::int64_t substep_us = c.sim.substep_ns / 1000;
    r.integer("substep_us", substep_us, 10, 5000);
    c.sim.substep_ns = substep_us * 1000;
    r.string("leader_trial", c.sim.leader_trial);
    r.finish();
  }
  {
    MapReader r = top.section("can");
    r.string("interface", c.can.interface);
    r.int_list("node_ids", c.can.node_ids, 4, 1, 127);
    r.integer("master_heartbeat_ms", c.can.master_heartbeat_ms, 1, 10'000);
    r.integer("bitrate_kbps", c.can.bitrate_kbps, 10, 1000);
    r.integer("sdo_timeout_ms", c.can.sdo_timeout_ms, 1, 10'000);
    {
      MapReader m = r.section("master_loss_reaction");
      MasterLossReaction& l = c.can.master_loss_reaction;
      m.integer("missed_heartbeats", l.missed_heartbeats, 2, 1000);
      m.choice("abort_connection", l.abort_connection,
               {{"fault", canopen::AbortConnection::fault_signal},
                {"quick_stop", canopen::AbortConnection::quick_stop},
                {"disable_voltage", canopen::AbortConnection::disable_voltage},
                {"none", canopen::AbortConnection::no_action}});
      m.choice("comm_error", l.comm_error,
               {{"no_change", canopen::CommErrorBehaviour::no_change},
                {"pre_operational", canopen::CommErrorBehaviour::pre_operational},
                {"stopped", canopen::CommErrorBehaviour::stopped}});
      m.finish();
    }
    const int consumer_ms =
        c.can.master_heartbeat_ms * c.can.master_loss_reaction.missed_heartbeats;
    r.retired_integer("heartbeat_consumer_ms", consumer_ms,
                      "the drives' consumer time is derived: can.master_heartbeat_ms x "
                      "can.master_loss_reaction.missed_heartbeats = " +
                          std::to_string(consumer_ms) + " ms");
    r.finish();
  }
  {
    MapReader r = top.section("arms");
    ArmsConfig& a = c.arms;
    r.choice("source", a.source, {{"simulated", ArmsSource::simulated}, {"can", ArmsSource::can}});
    r.choice("mode", a.mode,
             {{"torque", canopen::JointMode::torque}, {"position", canopen::JointMode::position}});
    r.integer("bitrate_kbps", a.bitrate_kbps, 10, 1000);
    r.number("increments_per_rev", a.increments_per_rev, 1.0, 1e9);
    r.number("gear_ratio", a.gear_ratio, 1e-3, 1e5);
    r.integer("max_torque_per_mille", a.max_torque_per_mille, 1, 32767);
    const char* sides[2] = {"left", "right"};
    for (std::size_t i = 0; i < 2; ++i) {
      MapReader b = r.section(sides[i]);
      b.string("interface", a.bus[i].interface);
      b.int_list("node_ids", a.bus[i].node_ids, 7, 1, 127);
      b.joint_array("polarity", a.bus[i].polarity, -1.0, 1.0);
      b.finish();
    }
    r.finish();
  }
  {
    MapReader r = top.section("model");
    r.string("path", c.model.path);
    r.choice("predictor", c.model.predictor,
             {{"float", PredictorKind::float_mlp},
              {"fixed", PredictorKind::fixed_mlp},
              {"constant_velocity", PredictorKind::constant_velocity},
              {"poly8", PredictorKind::poly8},
              {"oracle", PredictorKind::oracle}});
    {
      // Ranges are est::validate(GuardConfig)'s, so a file that loads always builds a guard.
      MapReader g = r.section("guard");
      est::GuardConfig& gc = c.model.guard;
      g.boolean("enabled", gc.enabled);
      g.number("time_constant_s", gc.time_constant_s, 0.05, 600.0);
      g.number("margin", gc.margin, 0.0, 1.0);
      g.number("alarm_budget_s", gc.alarm_budget_s, 0.0, 10.0);
      g.number("min_gain", gc.min_gain, 0.0, 1.0);
      g.number("min_evidence_s", gc.min_evidence_s, 0.0, 600.0);
      g.number("risk_allowance", gc.risk_allowance, 0.0, 1.0);
      g.number("risk_sigmas", gc.risk_sigmas, 0.0, 100.0);
      g.finish();
    }
    r.finish();
  }
  {
    // Without operator.input the safe choice per backend: nothing but a simulation arms itself.
    const YAML::Node op = root.IsMap() ? root["operator"] : YAML::Node();
    if (!(op && op.IsMap() && op["input"])) {
      c.operator_input.input =
          c.backend == Backend::sim ? OperatorKind::scripted : OperatorKind::socket;
    }
    MapReader r = top.section("operator");
    r.choice("input", c.operator_input.input,
             {{"scripted", OperatorKind::scripted}, {"socket", OperatorKind::socket}});
    r.number("arm_at_s", c.operator_input.arm_at_s, 0.0, 86400.0);
    r.number("disarm_at_s", c.operator_input.disarm_at_s, 0.0, 86400.0);
    r.string("socket_path", c.operator_input.socket_path);
    r.string("socket_group", c.operator_input.socket_group);
    r.integer("panel_node_id", c.operator_input.panel_node_id, 0, 127);
    r.integer("panel_timeout_ms", c.operator_input.panel_timeout_ms, 20, 10'000);
    r.finish();
  }
  {
    MapReader r = top.section("hil_push");
    r.vec3("force_n", c.hil_push.force_n, -50.0, 50.0);
    r.number("start_s", c.hil_push.start_s, 0.0, 86400.0);
    r.number("stop_s", c.hil_push.stop_s, 0.0, 86400.0);
    r.number("ramp_s", c.hil_push.ramp_s, 0.0, 60.0);
    r.finish();
  }
  {
    MapReader r = top.section("robot");
    model::MecanumGeometry& g = c.control.geometry;
    r.number("wheel_radius_m", g.wheel_radius_m, 0.01, 1.0);
    r.number("half_length_m", g.half_length_m, 0.05, 2.0);
    r.number("half_width_m", g.half_width_m, 0.05, 2.0);
    r.number("gripper_offset_m", c.estimator.gripper_offset_m, 0.0, 0.2);
    r.finish();
  }
  {
    MapReader r = top.section("control");
    ctrl::ControllerConfig& k = c.control;
    r.choice("mode", k.mode,
             {{"follow", ControlMode::follow},
              {"intent", ControlMode::intent},
              {"preview", ControlMode::preview}});
    r.joint_array("stiffness_nm_per_rad", k.stiffness_nm_per_rad, 0.0, 2000.0);
    r.joint_array("damping_nms_per_rad", k.damping_nms_per_rad, 0.0, 200.0);
    r.number("gain_xy_per_s", k.gain_xy_per_s, 0.0, 50.0);
    r.number("gain_yaw_per_s", k.gain_yaw_per_s, 0.0, 50.0);
    r.number("deadband_m", k.deadband_m, 0.0, 0.1);
    r.number("deadband_rad", k.deadband_rad, 0.0, 0.5);
    r.number("max_speed_mps", k.max_speed_mps, 0.0, 3.0);
    r.number("max_yaw_rate_radps", k.max_yaw_rate_radps, 0.0, 5.0);
    r.number("max_wheel_speed_radps", k.max_wheel_speed_radps, 0.0, 100.0);
    r.number("max_accel_mps2", k.max_accel_mps2, 0.0, 10.0);
    r.number("max_yaw_accel_radps2", k.max_yaw_accel_radps2, 0.0, 20.0);
    r.number("ff_gain", k.ff_gain, 0.0, 2.0);
    r.integer("ff_horizon_steps", k.ff_horizon_steps, 1, 50);
    r.integer("ff_window_steps", k.ff_window_steps, 1, 50);
    r.number("preview_smoothing", k.preview_smoothing, 0.0, 1e6);
    r.number("ff_max_speed_mps", k.ff_max_speed_mps, 0.0, 5.0);
    r.number("ff_max_disagreement_mps", k.ff_max_disagreement_mps, 0.0, 5.0);
    {
      MapReader t = r.section("tank");
      t.boolean("enabled", k.tank.enabled);
      t.number("initial_j", k.tank.initial_j, 0.0, 1000.0);
      t.number("max_j", k.tank.max_j, 0.0, 1000.0);
      t.number("harvest_fraction", k.tank.harvest_fraction, 0.0, 1.0);
      t.finish();
    }
    {
      MapReader t = r.section("lift");
      t.boolean("enabled", k.lift.enabled);
      t.number("gain", k.lift.gain, 0.0, 1.0);
      t.number("carried_force_n", k.lift.carried_force_n, 0.0, 500.0);
      t.number("force_time_s", k.lift.force_time_s, 0.05, 100.0);
      t.number("deflection_band_m", k.lift.deflection_band_m, 0.0, 0.2);
      t.number("max_lift_m", k.lift.max_lift_m, 0.0, 0.5);
      t.finish();
    }
    r.finish();
  }
  {
    MapReader r = top.section("safety");
    ctrl::SafetyConfig& s = c.safety;
    r.number("joint_position_margin_rad", s.joint_position_margin_rad, 0.0, 0.5);
    r.joint_array("max_effort_nm", s.max_effort_nm, 0.0, 500.0);
    r.number("max_gripper_displacement_m", s.max_gripper_displacement_m, 0.0, 1.0);
    r.number("max_grip_span_change_m", s.max_grip_span_change_m, 0.0, 1.0);
    r.number("max_base_speed_mps", s.max_base_speed_mps, 0.0, 5.0);
    r.number("max_base_yaw_rate_radps", s.max_base_yaw_rate_radps, 0.0, 10.0);
    r.number("max_base_accel_mps2", s.max_base_accel_mps2, 0.0, 50.0);
    r.integer("accel_window_ticks", s.accel_window_ticks, 1, ctrl::kMaxAccelWindowTicks);
    r.number("max_wheel_speed_radps", s.max_wheel_speed_radps, 0.0, 100.0);
    r.number("max_wheel_accel_radps2", s.max_wheel_accel_radps2, 0.0, 10'000.0);
    std::int64_t joint_age_ms = s.max_joint_age_ns / 1'000'000;
    r.integer("max_joint_age_ms", joint_age_ms, 1, 1000);
    s.max_joint_age_ns = joint_age_ms * 1'000'000;
    std::int64_t base_age_ms = s.max_base_age_ns / 1'000'000;
    r.integer("max_base_age_ms", base_age_ms, 1, 1000);
    s.max_base_age_ns = base_age_ms * 1'000'000;
    std::int64_t tpdo_age_ms = s.max_tpdo_age_ns / 1'000'000;
    r.integer("max_tpdo_age_ms", tpdo_age_ms, 1, 1000);
    s.max_tpdo_age_ns = tpdo_age_ms * 1'000'000;
    r.integer("drive_enable_grace_ticks", s.drive_enable_grace_ticks, 0, 100'000);
    r.number("max_table_speed_mps", s.max_table_speed_mps, 0.0, 10.0);
    r.number("max_table_accel_mps2", s.max_table_accel_mps2, 0.0, 200.0);
    r.integer("max_prediction_invalid_ticks", s.max_prediction_invalid_ticks, 0, 100'000);
    r.integer("max_consecutive_overruns", s.max_consecutive_overruns, 0, 100'000);
    r.integer("max_consecutive_write_failures", s.max_consecutive_write_failures, 0, 100'000);
    r.number("safe_stop_ramp_s", s.safe_stop_ramp_s, 0.0, 10.0);
    r.joint_array("hold_stiffness_nm_per_rad", s.hold_stiffness_nm_per_rad, 0.0, 2000.0);
    r.joint_array("hold_damping_nms_per_rad", s.hold_damping_nms_per_rad, 0.0, 200.0);
    r.finish();
  }
  top.finish();
}

// The heartbeat goes out from the loop's write(), at most once per tick and up to a tick late;
// the drives must not take one lost heartbeat plus a late tick or two for a lost master.
void validate_can(const Config& c, std::vector<std::string>& errors) {
  const CanConfig& can = c.can;
  const std::int64_t period_ms = (c.loop.period_ns + 999'999) / 1'000'000;
  if (std::int64_t{can.master_heartbeat_ms} * 1'000'000 < c.loop.period_ns) {
    errors.push_back(c.source + ": 'can.master_heartbeat_ms': expected at least loop.period_us (" +
                     std::to_string(c.loop.period_ns / 1000) +
                     " us: the loop sends one heartbeat per tick at most), got " +
                     std::to_string(can.master_heartbeat_ms));
  }
  const std::int64_t lo =
      can.master_heartbeat_ms + std::max<std::int64_t>(can.master_heartbeat_ms, 2 * period_ms);
  if (can.heartbeat_consumer_ms < lo || can.heartbeat_consumer_ms > 0xFFFF) {
    errors.push_back(
        c.source + ": 'can.master_loss_reaction.missed_heartbeats': expected the drives' " +
        "consumer time (0x1016:01 = can.master_heartbeat_ms x missed_heartbeats) in [" +
        std::to_string(lo) + ", 65535] ms (the heartbeat period plus one lost heartbeat and " +
        "two ticks), got " + std::to_string(can.master_loss_reaction.missed_heartbeats) + " (" +
        std::to_string(can.heartbeat_consumer_ms) + " ms)");
  }
  constexpr int kRates[] = {10, 20, 50, 125, 250, 500, 800, 1000};
  if (std::find(std::begin(kRates), std::end(kRates), can.bitrate_kbps) == std::end(kRates)) {
    errors.push_back(c.source + ": 'can.bitrate_kbps': expected one of CiA 301's bit rates " +
                     "10, 20, 50, 125, 250, 500, 800, 1000, got " +
                     std::to_string(can.bitrate_kbps));
    return;
  }
  const canopen::BusLoad load = wheel_bus_load(c);
  if (load.share > canopen::kMaxBusLoadShare) {
    char text[200];
    std::snprintf(text, sizeof text,
                  "expected a wheel bus load <= %.0f %%, got %.1f %% (%.0f frames/s, %.1f kbit/s "
                  "worst case at loop.period_us %lld)",
                  canopen::kMaxBusLoadShare * 100, load.share * 100, load.frames_per_s,
                  load.bits_per_s * 1e-3, static_cast<long long>(c.loop.period_ns / 1000));
    errors.push_back(c.source + ": 'can.bitrate_kbps': " + std::to_string(can.bitrate_kbps) +
                     " kbit/s: " + text);
  }
}

}  // namespace

void sync_shared_fields(Config& c) {
  c.can.heartbeat_consumer_ms =
      c.can.master_heartbeat_ms * c.can.master_loss_reaction.missed_heartbeats;
  const double period_s = static_cast<double>(c.loop.period_ns) * 1e-9;
  c.estimator.filter.sample_period_s = period_s;
  c.control.period_s = period_s;
  c.safety.period_s = period_s;
  c.estimator.geometry = c.control.geometry;
  c.control.lift.gripper_offset_m = c.estimator.gripper_offset_m;
  c.control.lift.stiffness_nm_per_rad = c.control.stiffness_nm_per_rad;
  c.control.lift.joint_margin_rad = c.safety.joint_position_margin_rad;
  c.estimator.max_bridged_gap_periods = static_cast<int>(std::max<std::int64_t>(
      1, static_cast<std::int64_t>(c.loop.max_bridged_gap_ms) * 1'000'000 / c.loop.period_ns));
}

void validate_cross_fields(const Config& c, std::vector<std::string>& errors) {
  const std::string& f = c.source;
  const int rows = c.telemetry.ring_rows;
  if (rows <= 0 || (rows & (rows - 1)) != 0) {
    errors.push_back(f + ": 'telemetry.ring_rows': expected a power of two, got " +
                     std::to_string(rows));
  }
  if (c.telemetry.on_full == OnRingFull::wait && c.backend != Backend::sim) {
    errors.push_back(f + ": 'telemetry.on_full': expected drop with backend socketcan "
                         "(only a lockstep simulation may wait for the logger), got wait");
  }
  if (c.loop.realtime == RealtimePolicy::off &&
      (c.loop.sched_fifo_priority != 0 || c.loop.lock_memory || c.loop.cpu >= 0 ||
       c.loop.flush_denormals)) {
    errors.push_back(f +
                     ": 'loop.realtime': expected best_effort or required when "
                     "sched_fifo_priority, lock_memory, cpu or flush_denormals are set, got off");
  }
  if (c.estimator.max_bridged_gap_periods > ctrl::kMaxBridgedGapPeriods) {
    errors.push_back(f + ": 'loop.max_bridged_gap_ms': expected at most " +
                     std::to_string(ctrl::kMaxBridgedGapPeriods) + " periods (" +
                     std::to_string(ctrl::kMaxBridgedGapPeriods * c.loop.period_ns / 1'000'000) +
                     " ms), got " + std::to_string(c.loop.max_bridged_gap_ms));
  }
  if (c.sim.substep_ns > c.loop.period_ns || c.loop.period_ns % c.sim.substep_ns != 0) {
    errors.push_back(f + ": 'sim.substep_us': expected a divisor of loop.period_us (" +
                     std::to_string(c.loop.period_ns / 1000) + "), got " +
                     std::to_string(c.sim.substep_ns / 1000));
  }
  if (c.loop.period_ns != 5'000'000 && !c.model.path.empty()) {
    // The network was trained on 200 Hz samples; a different period silently breaks it.
    errors.push_back(f + ": 'loop.period_us': expected 5000 when a model is loaded (the "
                         "estimator's window is 150 samples at 200 Hz), got " +
                     std::to_string(c.loop.period_ns / 1000));
  }
  if (c.operator_input.input == OperatorKind::scripted && c.backend != Backend::sim) {
    errors.push_back(f +
                     ": 'operator.input': expected socket with backend socketcan (a "
                     "scripted operator arms by itself; only a simulation may), got scripted");
  }
  validate_can(c, errors);
  if (c.operator_input.panel_node_id != 0) {
    bool clash = false;
    for (int n : c.can.node_ids) clash = clash || n == c.operator_input.panel_node_id;
    if (c.backend != Backend::socketcan || c.operator_input.input != OperatorKind::socket ||
        clash) {
      errors.push_back(f +
                       ": 'operator.panel_node_id': expected 0 unless backend is socketcan "
                       "with operator.input socket, and an id no drive uses, got " +
                       std::to_string(c.operator_input.panel_node_id));
    }
  }
  if (c.operator_input.input == OperatorKind::socket && c.operator_input.socket_path.empty()) {
    errors.push_back(f +
                     ": 'operator.socket_path': expected a path for the control socket, got \"\"");
  }
  if (c.operator_input.disarm_at_s > 0.0 &&
      c.operator_input.disarm_at_s <= c.operator_input.arm_at_s) {
    errors.push_back(f + ": 'operator.disarm_at_s': expected 0 (never) or later than arm_at_s (" +
                     std::to_string(c.operator_input.arm_at_s) + ")");
  }
  validate_arms(c, errors);
  // The binary's backend judges what only it knows (a simulated task's name); a backend this
  // binary does not contain is refused here, before anything starts.
  if (const BackendEntry* b = find_backend(c.backend)) {
    if (b->check) b->check(c, errors);
  } else {
    errors.push_back(missing_backend_error(c));
  }
  if (!c.sim.leader_trial.empty() && c.backend != Backend::sim) {
    errors.push_back(f + ": 'sim.leader_trial': expected \"\" unless backend is sim, got \"" +
                     c.sim.leader_trial + "\"");
  }
  const HilPushConfig& push = c.hil_push;
  if (push.enabled() && c.backend != Backend::socketcan) {
    // The sim backend has a simulated human; a push there would be silently ignored.
    errors.push_back(f + ": 'hil_push.force_n': expected [0, 0, 0] (no push) unless backend is "
                         "socketcan, got a non-zero force with backend " + to_string(c.backend));
  }
  if (push.enabled() && push.stop_s < push.start_s + 2.0 * push.ramp_s) {
    errors.push_back(f + ": 'hil_push.stop_s': expected at least start_s + 2 * ramp_s (" +
                     std::to_string(push.start_s + 2.0 * push.ramp_s) + "), got " +
                     std::to_string(push.stop_s));
  }
  if (c.control.max_speed_mps > c.safety.max_base_speed_mps) {
    errors.push_back(f + ": 'control.max_speed_mps': expected at most safety.max_base_speed_mps (" +
                     std::to_string(c.safety.max_base_speed_mps) + "), got " +
                     std::to_string(c.control.max_speed_mps));
  }
  // The modules' own checks (relations between their fields), reported under their section.
  if (std::int64_t{c.loop.warm_up_us} * 1000 >= c.loop.period_ns) {
    errors.push_back(f + ": 'loop.warm_up_us': expected less than loop.period_us (" +
                     std::to_string(c.loop.period_ns / 1000) + "), got " +
                     std::to_string(c.loop.warm_up_us));
  }
  if (c.sim.duration_s == kDurationPlan && c.backend != Backend::sim) {
    errors.push_back(f +
                     ": 'sim.duration_s': expected seconds (0 = until SIGTERM): plan needs "
                     "backend sim (only a simulated task has a plan)");
  }
  if (!c.watchdog.device.empty() && !c.watchdog.enabled) {
    // The device is fed on the in-process watchdog's word; without it nothing would withhold.
    errors.push_back(f +
                     ": 'watchdog.device': expected \"\" when watchdog.enabled is false, got \"" +
                     c.watchdog.device + "\"");
  }
  if (!c.watchdog.device.empty() && c.watchdog.device_timeout_s * 1000LL <=
                                        c.watchdog.missed_periods * c.loop.period_ns / 1'000'000) {
    errors.push_back(f +
                     ": 'watchdog.device_timeout_s': expected longer than the loop's watchdog "
                     "timeout (missed_periods x period)");
  }
  if (const char* e = ctrl::validate(c.estimator)) errors.push_back(f + ": robot/estimator: " + e);
  if (const char* e = ctrl::validate(c.control)) errors.push_back(f + ": control." + e);
  if (const char* e = ctrl::validate(c.safety)) errors.push_back(f + ": safety." + e);
}

ConfigResult load_config_string(const std::string& text, const std::string& name) {
  ConfigResult r;
  r.config.source = name;
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    r.errors.push_back(name + ":" + std::to_string(e.mark.line + 1) + ":" +
                       std::to_string(e.mark.column + 1) + ": YAML syntax error: " + e.msg);
    return r;
  }
  if (!root || root.IsNull()) {
    r.errors.push_back(name + ": expected a mapping of sections (backend, loop, ...), got an "
                              "empty document");
    return r;
  }
  if (!root.IsMap()) {
    r.errors.push_back(name + ":" + std::to_string(root.Mark().line + 1) +
                       ": expected a mapping of sections at the top level");
    return r;
  }
  try {
    read_config(root, name, r.config, r.errors);
  } catch (const YAML::Exception& e) {
    r.errors.push_back(name + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  sync_shared_fields(r.config);
  if (r.errors.empty()) validate_cross_fields(r.config, r.errors);
  return r;
}

ConfigResult load_config_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    ConfigResult r;
    r.config.source = path;
    r.errors.push_back(path + ": cannot open the config file (expected a readable YAML file)");
    return r;
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  return load_config_string(ss.str(), path);
}

}  // namespace tandem::app
