#include "app/system.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "app/operator_pair.hpp"
#include "hal/canopen/input_node.hpp"

namespace tandem::app {
namespace {

std::string format_fault(const ctrl::FaultRecord& f) {
  char buf[160];
  if (f.index >= 0) {
    std::snprintf(buf, sizeof buf, "%s[%d]=%g @%llu", f.name, f.index, f.value,
                  static_cast<unsigned long long>(f.tick));
  } else {
    std::snprintf(buf, sizeof buf, "%s @%llu", f.name, static_cast<unsigned long long>(f.tick));
  }
  return buf;
}

}  // namespace

std::unique_ptr<System> System::create(const Config& config, bool realtime, std::string& error) {
  std::unique_ptr<System> s(new System(config));
  const Config& c = s->config_;
  if (c.model.predictor == PredictorKind::oracle && c.backend != Backend::sim) {
    error = c.source + ": 'model.predictor': oracle reads the simulated leader's true future " +
            "intent; backend " + to_string(c.backend) +
            " has none; expected float, fixed, constant_velocity or poly8";
    return nullptr;
  }
  s->backend_ = make_backend(c, realtime, error);
  if (!s->backend_) return nullptr;
  // (A sim backend without a reference, should there be one, is refused by make_predictor.)
  if (!make_predictor(c.model, s->predictor_, error, s->backend_->reference())) return nullptr;

  s->estimator_ = std::make_unique<ctrl::StateEstimator>(c.estimator);
  s->controller_ = std::make_unique<ctrl::Controller>(c.control);
  s->safety_ = std::make_unique<ctrl::SafetyMonitor>(c.safety);

  const double period_s = static_cast<double>(c.loop.period_ns) * 1e-9;
  double duration_s = c.sim.duration_s;
  // plan: the whole plan of the simulated task plus a second to settle. 0: until SIGINT/SIGTERM.
  if (duration_s == kDurationPlan) {
    const double plan_s = s->backend_->plan_duration_s();
    if (plan_s <= 0.0) {
      error =
          c.source + ": 'sim.duration_s': plan: backend " + s->backend_->name() + " has no plan";
      return nullptr;
    }
    duration_s = plan_s + 1.0;
  }
  s->duration_ticks_ =
      static_cast<std::uint64_t>(std::llround(std::max(duration_s, 0.0) / period_s));
  s->linger_ticks_ = static_cast<int>(std::lround(0.5 / period_s));
  // Hard cap: the stop ramp, the linger and a margin beyond the requested duration (none when
  // the run has no duration).
  const auto ramp_ticks = static_cast<std::uint64_t>(std::ceil(c.safety.safe_stop_ramp_s / period_s));
  s->max_ticks_ = s->duration_ticks_ == 0 ? 0
                                          : s->duration_ticks_ + 2 * ramp_ticks +
                                                static_cast<std::uint64_t>(s->linger_ticks_) + 400;

  RobotBackend& b = *s->backend_;
  const OperatorConfig& oc = c.operator_input;
  if (oc.input == OperatorKind::socket) {
    ctlsock::ControlSocketOptions so;
    so.path = oc.socket_path;
    so.group = oc.socket_group;
    s->socket_ = std::make_unique<ctlsock::ControlSocket>(so);
    s->operator_ = s->socket_.get();
    if (oc.panel_node_id != 0) {
      canopen::CanopenWheelBase* master = b.wheel_bus_master();
      if (master == nullptr) {
        error = c.source + ": 'operator.panel_node_id': backend " + b.name() +
                " has no CAN bus to share with a panel";
        return nullptr;
      }
      canopen::InputNodeConfig pc;
      pc.node_id = static_cast<std::uint8_t>(oc.panel_node_id);
      pc.heartbeat_timeout_ns = pc.tpdo_timeout_ns = std::int64_t{oc.panel_timeout_ms} * 1'000'000;
      auto panel = std::make_unique<canopen::CanInputNode>(b.loop_clock(), pc);
      master->set_foreign_sink(panel.get());
      s->other_input_ = std::make_unique<OperatorPair>(std::move(panel), *s->socket_);
      s->operator_ = s->other_input_.get();
    }
  } else {
    s->other_input_ = b.scripted_operator(oc);
    if (s->other_input_ == nullptr) {
      error = c.source + ": 'operator.input': scripted: backend " + b.name() +
              " has no simulated operator (expected socket)";
      return nullptr;
    }
    s->operator_ = s->other_input_.get();
  }
  const std::int64_t warm_up_ns = b.lockstep() ? 0 : std::int64_t{c.loop.warm_up_us} * 1000;
  s->runner_ = std::make_unique<Runner>(b.loop_clock(), s->wall_, c.loop.period_ns, warm_up_ns);
  s->log_ = std::make_unique<TelemetryLogger>(static_cast<std::size_t>(c.telemetry.ring_rows),
                                              c.telemetry.on_full);
  if (c.watchdog.enabled) {
    WatchdogTimeouts t;
    t.loop_ns = b.lockstep() ? c.watchdog.lockstep_timeout_ns
                             : c.watchdog.missed_periods * c.loop.period_ns;
    t.startup_ns = c.watchdog.startup_timeout_ns;
    t.shutdown_ns = c.watchdog.shutdown_timeout_ns;
    s->watchdog_ = std::make_unique<Watchdog>(s->runner_->last_tick_end_ns(), s->wall_, t,
                                              c.watchdog.stop_retry_ns, &b.emergency_stop());
    if (!c.watchdog.device.empty()) {
      s->device_watchdog_ = std::make_unique<DeviceWatchdog>(
          make_linux_watchdog(), c.watchdog.device, c.watchdog.device_timeout_s,
          s->runner_->tick_counter(), *s->watchdog_);
    }
  }
  s->build_tick(s->predictor_.predictor.get());
  return s;
}

void System::build_tick(est::Predictor* predictor) {
  RobotBackend& b = *backend_;
  TickSettings ts;
  ts.duration_ticks = duration_ticks_;
  ts.linger_ticks = linger_ticks_;
  ts.end_when_stopped = config_.operator_input.input == OperatorKind::scripted;
  tick_ = std::make_unique<ControlTick>(b.loop_clock(), b.arms(), b.base(), *estimator_, predictor,
                                        *controller_, *safety_, ts);
  tick_->set_reference(b.reference());
  tick_->set_guard(predictor_.guard);
  tick_->set_telemetry(log_.get());
  if (watchdog_) tick_->set_watchdog_flag(&watchdog_->tripped_flag());
  tick_->set_operator(operator_);
}

System::~System() { finish(); }

void System::replace_predictor_for_test(est::Predictor* p) { build_tick(p); }

bool System::start(std::string& error) {
  // From here on a hang anywhere (a bus that never answers an SDO) is the watchdog's; it runs on
  // the loop's priority + 1 later (set in run(): this thread is not real-time yet).
  if (watchdog_) watchdog_->start(WatchdogPhase::startup);
  if (device_watchdog_ && !device_watchdog_->start(error)) {
    error = config_.source + ": 'watchdog.device': " + error;
    return false;
  }
  if (!log_->start(config_.telemetry.log_path, error)) return false;
  // The control socket first: `tandem ctl status` answers while the drives boot.
  if (socket_ && !socket_->start(error)) return false;
  if (!backend_->start(error)) return false;
  if (watchdog_ && watchdog_->tripped()) {
    error = config_.source + ": start-up took longer than 'watchdog.startup_timeout_ms' (" +
            std::to_string(config_.watchdog.startup_timeout_ns / 1'000'000) +
            " ms); the watchdog stopped the drives";
    return false;
  }
  return true;
}

void System::step(const TickTiming& t) {
  backend_->before_tick();
  if (hook_ != nullptr) hook_->before_tick(t);
  tick_->step(t);
}

bool System::finished() const { return tick_->finished(); }

void System::prepare() {
  if (est::Predictor* p = predictor_.predictor.get()) p->prefetch();
}

void System::run(const std::atomic<bool>& stop) {
  const int loop_priority = config_.loop.realtime == RealtimePolicy::off ? 0 : config_.loop.sched_fifo_priority;
  if (watchdog_) {
    // A fresh thread at the loop's priority + 1: a loop spinning at its own priority on the
    // same CPU cannot starve it, and it wakes only for the loop's deadline.
    const bool tripped = watchdog_->tripped();
    watchdog_->stop();
    const int avoid_cpu = config_.loop.realtime == RealtimePolicy::off ? -1 : config_.loop.cpu;
    if (!tripped) {
      watchdog_->start(WatchdogPhase::loop, loop_priority > 0 ? std::min(loop_priority + 1, 99) : 0,
                       avoid_cpu);
    }
  }
  runner_->run(*this, stop, max_ticks_);
  if (watchdog_) watchdog_->enter(WatchdogPhase::shutdown);
}

void System::finish() {
  if (finished_run_) return;
  finished_run_ = true;
  // Shutdown blocks on the bus too (disable, NMT stop): still watched, with its own budget.
  if (watchdog_ && watchdog_->phase() != WatchdogPhase::idle)
    watchdog_->enter(WatchdogPhase::shutdown);
  if (backend_) backend_->shutdown();
  if (socket_) socket_->stop();
  if (log_) log_->stop();
  // Orderly: the drives are stopped. The device is disarmed before the watchdog it listens to.
  if (device_watchdog_) device_watchdog_->stop();
  if (watchdog_) watchdog_->stop();
}

RunSummary System::summary() const {
  RunSummary s;
  const Config& c = config_;
  s.backend = backend_->name();
  s.task = c.sim.task;
  s.mode = ctrl::to_string(c.control.mode);
  s.seed = c.sim.seed;
  const RunnerStats& rs = runner_->stats();
  s.ticks = rs.ticks;
  s.sim_time_s = static_cast<double>(rs.ticks) * static_cast<double>(c.loop.period_ns) * 1e-9;
  s.overruns = rs.overruns;
  s.skipped_periods = rs.skipped_periods;
  s.watchdog_trips = watchdog_ ? watchdog_->trips() : 0;
  s.watchdog_stop_rounds = watchdog_ ? watchdog_->stop_rounds() : 0;
  s.watchdog_stop_failed_frames = watchdog_ ? watchdog_->stop_failed_frames() : 0;
  s.watchdog_trip_phase =
      watchdog_ && watchdog_->tripped() ? to_string(watchdog_->trip_phase()) : "";
  s.watchdog_wakeups = watchdog_ ? watchdog_->wakeups() : 0;
  if (device_watchdog_) {
    const DeviceWatchdogStats d = device_watchdog_->stats();
    s.watchdog_device = {c.watchdog.device, d.identity, d.timeout_s, d.feeds, d.withheld};
  }
  s.tick_compute_us = summarize(rs.compute);
  s.wakeup_latency_us = summarize(rs.wakeup_latency);
  s.safety_state = ctrl::to_string(safety_->state());
  s.max_grip_span_change_m = safety_->max_grip_span_change_seen_m();
  for (int i = 0; i < safety_->fault_count(); ++i)
    s.faults.push_back(format_fault(safety_->fault_at(i)));
  for (int i = 0; i < tick_->cleared_fault_count(); ++i) {
    s.faults_cleared.push_back(format_fault(tick_->cleared_fault(i)));
  }
  const OperatorCounts& oc = tick_->operator_counts();
  s.operator_input = {
      to_string(c.operator_input.input), oc.arms, oc.disarms, oc.resets, oc.estops, oc.refused};
  const TickMetrics& m = tick_->metrics();
  s.rms_interaction_force_n = m.interaction_force_n.rms();
  s.rms_planar_force_n = m.planar_force_n.rms();
  s.rms_base_velocity_error_mps = m.base_velocity_error_mps.rms();
  s.peak_interaction_force_n = m.interaction.peak_force_n();
  s.human_work_j = m.interaction.human_work_j();
  s.human_positive_work_j = m.interaction.human_positive_work_j();
  s.human_vertical_force_mean_n = m.interaction.human_vertical_force_mean_n();
  if (const auto lag = m.interaction.lag()) {
    s.lag_s = lag->lag_s;
    s.lag_correlation = lag->correlation;
  }
  s.base_jerk_rms_mps3 = m.interaction.base_jerk_rms_mps3();
  s.time_to_complete_s = m.interaction.time_to_complete_s();
  s.prediction_mse_mps2 = m.prediction.mse_mps2();
  s.predictions_scored = m.prediction.scored();
  if (const est::GuardedPredictor* g = predictor_.guard) {
    const est::GuardState& gs = g->state();
    s.guard.enabled = true;
    const double preds = static_cast<double>(std::max<std::uint64_t>(gs.predictions, 1));
    const double steps = 3.0 * static_cast<double>(std::max<std::uint64_t>(gs.scored_steps, 1));
    s.guard.fallback_fraction = static_cast<double>(gs.fallback_predictions) / preds;
    s.guard.const_vel_fraction = static_cast<double>(gs.held_predictions) / preds;
    s.guard.mean_weight = gs.weight_sum / preds;
    s.guard.risk_limited_fraction = static_cast<double>(gs.risk_limited_predictions) / preds;
    s.guard.net_mse_mps2 = gs.total_net_se / steps;
    s.guard.const_vel_mse_mps2 = gs.total_const_vel_se / steps;
    s.guard.guarded_mse_mps2 = gs.total_guarded_se / steps;
    s.guard.scored_steps = gs.scored_steps;
  }
  {
    const ctrl::EnergyTankState& t = controller_->output().tank;
    s.tank.enabled = controller_->config().tank.enabled;
    s.tank.energy_j = t.energy_j;
    s.tank.delivered_j = t.delivered_j;
    s.tank.absorbed_j = t.absorbed_j;
    s.tank.unlimited_j = t.unlimited_j;
    s.tank.limited_ticks = t.limited_ticks;
  }
  if (const est::SaturationCounts* f = predictor_.fixed_saturation) {
    s.fixed_saturation.fixed = true;
    s.fixed_saturation.input = f->input;
    s.fixed_saturation.output = f->output;
    for (std::size_t l = 0; l < s.fixed_saturation.hidden.size(); ++l) s.fixed_saturation.hidden[l] = f->hidden[l];
  }
  s.intent_ticks = m.intent_ticks;
  s.running_ticks = m.running_ticks;
  s.log_rows = log_->written();
  s.log_rows_dropped = log_->dropped();
  s.hal_write_failures = tick_->hal_write_failures();
  s.have_goal = backend_->goal_error_m(s.goal_error_m);
  return s;
}

}  // namespace tandem::app
