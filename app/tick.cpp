#include "app/tick.hpp"

#include <cmath>

namespace tandem::app {

namespace {

float max_abs(const hal::JointArray& a) {
  double m = 0;
  for (double x : a) m = std::abs(x) > m || std::isnan(x) ? std::abs(x) : m;
  return static_cast<float>(m);
}

}  // namespace

ControlTick::ControlTick(hal::Clock& clock, hal::ArmJoints& arms, hal::WheelBase& base,
                         ctrl::StateEstimator& estimator, est::Predictor* predictor,
                         ctrl::Controller& controller, ctrl::SafetyMonitor& safety,
                         const TickSettings& settings)
    : clock_(clock),
      arms_(arms),
      base_(base),
      estimator_(estimator),
      predictor_(predictor),
      controller_(controller),
      safety_(safety),
      settings_(settings) {
  metrics_.interaction = InteractionMetrics(controller_.config().period_s);
}

const ctrl::SafetyOutput& ControlTick::compute(const ctrl::SensorFrame& frame,
                                               const TickTiming& t) {
  frame_ = frame;
  if (!watchdog_seen_ && watchdog_tripped_ != nullptr &&
      watchdog_tripped_->load(std::memory_order_acquire)) {
    // The watchdog already stopped the drives on its own path; the monitor must not re-enable
    // them when the loop comes back.
    watchdog_seen_ = true;
    safety_.raise(kWatchdogFault, t.index);
  }
  const bool duration_over = settings_.duration_ticks != 0 && t.index >= settings_.duration_ticks;
  if (!stop_sent_ && (duration_over || stop_requested_.load(std::memory_order_relaxed))) {
    stop_sent_ = true;
    safety_.request_stop();
  }

  const ctrl::StateEstimate& e = estimator_.update(frame_);
  prediction_steps_ = 0;
  // After a gap the estimator could not bridge the window holds a broken history: it refills
  // (and feed-forward waits for it) instead of predicting across the hole.
  if (predictor_ != nullptr && e.history_reset) predictor_->reset();
  if (predictor_ != nullptr && e.valid) {
    for (int i = 0; i < e.new_samples; ++i)
      predictor_->push(e.samples[static_cast<std::size_t>(i)]);
    if (predictor_->ready()) {
      predictor_->predict(est::kHorizon, prediction_);
      prediction_steps_ = est::kHorizon;
    }
  }
  const ctrl::ControlOutput& c = controller_.step(e, prediction_, prediction_steps_);

  apply_operator(t);
  ctrl::SafetyTick st;
  st.tick = t.index;
  st.overrun = t.skipped_periods > 0;
  st.prediction_ok =
      prediction_steps_ == 0 || ctrl::prediction_finite(prediction_, prediction_steps_);
  st.write_failed = last_write_ == hal::Status::failed;
  st.write_refused = last_write_ == hal::Status::invalid_arg;
  const ctrl::SafetyOutput& s = safety_.step(frame_, e, c, st);
  controller_.commanded(s.wheels);
  controller_.arms_commanded(s.arm, s.state == ctrl::SafetyState::running);

  if (s.state == ctrl::SafetyState::fault) disarming_ = false;
  if (disarming_ && s.state == ctrl::SafetyState::safe_stop && s.stop_complete) {
    // The disarm's stop is done and the drives are off: back to init, ready for a new arm.
    disarming_ = false;
    safety_.reset();
  }
  // A completed stop (requested or after a fault) keeps being commanded for a while, so the
  // drives really receive it and the log shows the base standing still.
  if (s.stop_complete || s.state == ctrl::SafetyState::fault) ++stopped_ticks_;
  const bool idle_stop =
      stop_sent_ && (s.state == ctrl::SafetyState::init || s.state == ctrl::SafetyState::ready);
  const bool stopped_long = stopped_ticks_ > settings_.linger_ticks;
  finished_ =
      (stop_sent_ && (idle_stop || stopped_long)) || (settings_.end_when_stopped && stopped_long);
  publish_operator(s, t);

  update_metrics(e, c, t);
  fill_row(t, e, c, s);
  pub_state_.store(row_.safety_state, std::memory_order_relaxed);
  pub_speed_.store(static_cast<float>(std::hypot(e.base_twist.vx_mps, e.base_twist.vy_mps)),
                   std::memory_order_relaxed);
  pub_force_.store(row_.interaction_force_n[0] + row_.interaction_force_n[1],
                   std::memory_order_relaxed);
  return s;
}

void ControlTick::step(const TickTiming& t) {
  ctrl::SensorFrame f;
  for (int arm = 0; arm < hal::kArms; ++arm) {
    const auto a = static_cast<std::size_t>(arm);
    f.arm_status[a] = arms_.read(arm, f.arm[a]);
  }
  f.base_status = base_.read(f.base);
  op_ = hal::OperatorInputs{};
  op_read_ = operator_ != nullptr ? operator_->read(op_) : hal::Status::ok;
  // The frame's time is taken after the reads: every age the monitor computes is then the age at
  // the decision, never less than the age a backend judged its own freshness by. Sampled before,
  // a slow read let the CANopen master call the base stale a tick before the monitor saw which
  // drive's TPDO was old.
  f.now_ns = clock_.now_ns();

  const ctrl::SafetyOutput& s = compute(f, t);

  // The worst write of this tick reaches the monitor with the next one.
  last_write_ = hal::Status::ok;
  const auto note = [this](hal::Status w) {
    if (w == hal::Status::ok) return;
    ++write_failures_;
    if (last_write_ != hal::Status::invalid_arg) last_write_ = w;
  };
  for (int arm = 0; arm < hal::kArms; ++arm)
    note(arms_.write(arm, s.arm[static_cast<std::size_t>(arm)]));
  note(base_.write(s.wheels));
  if (log_ != nullptr) log_->push(row_);
}

void ControlTick::answer(bool accepted, const char* reason) {
  if (!accepted) {
    ++op_counts_.refused;
  } else if (op_.command == hal::OperatorCommand::arm) {
    ++op_counts_.arms;
  } else if (op_.command == hal::OperatorCommand::disarm) {
    ++op_counts_.disarms;
  } else if (op_.command == hal::OperatorCommand::reset) {
    ++op_counts_.resets;
  } else if (op_.command == hal::OperatorCommand::estop) {
    ++op_counts_.estops;
  }
  ++op_status_.answered;
  op_status_.last_command = op_.command;
  op_status_.last_accepted = accepted;
  op_status_.last_reason = reason;
}

// Before the monitor's step, so an accepted arm runs this very tick; every decision is the
// monitor's state machine (start, request_stop, reset, raise), the tick only routes to it.
void ControlTick::apply_operator(const TickTiming& t) {
  if (op_read_ == hal::Status::failed || op_read_ == hal::Status::invalid_arg) {
    safety_.raise(kOperatorLost, t.index);
  }
  if (op_.estop) safety_.raise(kOperatorEstop, t.index);
  const ctrl::SafetyState state = safety_.state();
  const bool stop_done = state == ctrl::SafetyState::safe_stop && safety_.output().stop_complete;
  switch (op_.command) {
    case hal::OperatorCommand::none:
      break;
    case hal::OperatorCommand::arm:
      if (stop_sent_)
        answer(false, "the run is ending");
      else if (op_.estop)
        answer(false, "e-stop pressed");
      else if (!op_.enable_held)
        answer(false, "enable button not held");
      else if (state == ctrl::SafetyState::running)
        answer(false, "already armed");
      else if (state == ctrl::SafetyState::init)
        answer(false, "not ready: checks not passing");
      else if (state == ctrl::SafetyState::safe_stop && !stop_done)
        answer(false, "stopping");
      else if (state != ctrl::SafetyState::ready)
        answer(false, "fault latched: reset first");
      else if (safety_.start())
        answer(true, "armed");
      else
        answer(false, "not ready");
      break;
    case hal::OperatorCommand::disarm:
      if (state == ctrl::SafetyState::running) {
        safety_.request_stop();
        disarming_ = true;
        answer(true, "stopping");
      } else {
        answer(true, state == ctrl::SafetyState::safe_stop && !stop_done ? "already stopping"
                                                                         : "already disarmed");
      }
      break;
    case hal::OperatorCommand::reset:
      // A fault first ramps the wheels down (safe_stop), then latches (fault): mid-ramp there is
      // something to reset, just not yet.
      if (state == ctrl::SafetyState::safe_stop && !stop_done && safety_.fault_count() > 0) {
        answer(false, "stopping: reset once the stop is complete");
      } else if (state != ctrl::SafetyState::fault && !stop_done) {
        answer(false, "nothing to reset");
      } else if (op_.estop) {
        answer(false, "e-stop still pressed");
      } else if (stop_sent_) {
        answer(false, "the run is ending");
      } else {
        keep_faults();
        safety_.reset();  // cannot refuse: fault or a completed stop, checked above
        stopped_ticks_ = 0;
        disarming_ = false;
        answer(true, "faults cleared, disarmed");
      }
      break;
    case hal::OperatorCommand::estop:
      safety_.raise(kOperatorEstop, t.index);
      answer(true, "e-stop");
      break;
  }
  // The dead-man: letting go of the enable button while armed is a disarm.
  if (!op_.enable_held && safety_.state() == ctrl::SafetyState::running) {
    safety_.request_stop();
    disarming_ = true;
  }
}

void ControlTick::keep_faults() {
  for (int i = 0; i < safety_.fault_count() && cleared_count_ < kMaxClearedFaults; ++i) {
    cleared_[static_cast<std::size_t>(cleared_count_++)] = safety_.fault_at(i);
  }
}

void ControlTick::publish_operator(const ctrl::SafetyOutput& s, const TickTiming& t) {
  hal::OperatorStatus& o = op_status_;
  const ctrl::SafetyState now = safety_.state();  // after a disarm's reset: init
  switch (now) {
    case ctrl::SafetyState::init:
      o.state = hal::ArmState::disarmed;
      break;
    case ctrl::SafetyState::ready:
      o.state = hal::ArmState::ready;
      break;
    case ctrl::SafetyState::running:
      o.state = hal::ArmState::armed;
      break;
    case ctrl::SafetyState::safe_stop:
      o.state = s.stop_complete ? hal::ArmState::disarmed : hal::ArmState::stopping;
      break;
    case ctrl::SafetyState::fault:
      o.state = hal::ArmState::fault;
      break;
  }
  o.safety_state = ctrl::to_string(now);
  o.fault_count = static_cast<std::uint32_t>(safety_.fault_count());
  o.first_fault = safety_.fault_count() > 0 ? safety_.fault_at(0).name : "";
  o.tick = t.index;
  if (operator_ != nullptr) operator_->publish(o);
}

void ControlTick::update_metrics(const ctrl::StateEstimate& e, const ctrl::ControlOutput& c,
                                 const TickTiming& t) {
  if (e.history_reset) metrics_.prediction.break_chain();
  if (e.valid) {
    for (int i = 0; i < e.new_samples; ++i) {
      metrics_.prediction.add_measurement(e.samples[static_cast<std::size_t>(i)]);
    }
    if (prediction_steps_ == est::kHorizon) metrics_.prediction.add_prediction(prediction_);
  } else {
    metrics_.prediction.break_chain();
  }
  const bool running = safety_.state() == ctrl::SafetyState::running;
  // Differences and lags pair consecutive running ticks one period apart only.
  if (!running || t.skipped_periods > 0) metrics_.interaction.break_chain();
  if (!running) return;
  ++metrics_.running_ticks;
  if (c.feedforward_used) ++metrics_.intent_ticks;
  double force = 0;
  for (std::size_t a = 0; a < hal::kArms; ++a) {
    const ctrl::Vec3& v = e.gripper_force_n[a];
    const double f = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    row_.interaction_force_n[a] = static_cast<float>(f);
    force += f;
  }
  metrics_.interaction_force_n.add(force);
  metrics_.planar_force_n.add(std::hypot(e.gripper_force_n[0][0] + e.gripper_force_n[1][0],
                                         e.gripper_force_n[0][1] + e.gripper_force_n[1][1]));
  metrics_.interaction.add_force(force);
  if (reference_ != nullptr) metrics_.interaction.add_truth(reference_->truth());
  // The base's motion at the table point whose intended velocity is known: with a reference
  // (simulation), the table centre and the leader's intent; without one, the handle (the grippers'
  // mid-point) and its measured velocity, turned into the base frame by the odometry heading.
  ReferenceVelocity::InBase ref;
  if (reference_ != nullptr) {
    ref = reference_->in_base_frame();
  } else {
    const auto& g = e.gripper_position_m;
    ref.x_m = 0.5 * (g[0][0] + g[1][0]);
    ref.y_m = 0.5 * (g[0][1] + g[1][1]);
    const double cy = std::cos(e.base_pose.yaw_rad);
    const double sy = std::sin(e.base_pose.yaw_rad);
    const auto wx = static_cast<double>(e.sample[0]);
    const auto wy = static_cast<double>(e.sample[1]);
    ref.vx_mps = cy * wx + sy * wy;
    ref.vy_mps = -sy * wx + cy * wy;
  }
  const double err =
      base_velocity_error_mps(e.base_twist, ref.x_m, ref.y_m, ref.vx_mps, ref.vy_mps);
  if (std::isfinite(err)) metrics_.base_velocity_error_mps.add(err);
}

void ControlTick::fill_row(const TickTiming& t, const ctrl::StateEstimate& e,
                           const ctrl::ControlOutput& c, const ctrl::SafetyOutput& s) {
  TelemetryRow& r = row_;
  r.tick = t.index;
  r.time_s = static_cast<double>(frame_.now_ns) * 1e-9;
  for (std::size_t i = 0; i < 3; ++i) {
    r.table_velocity_mps[i] = e.sample[i];
    r.table_accel_mps2[i] = e.sample[i + 3];
  }
  const int h = controller_.config().ff_horizon_steps - 1;
  for (std::size_t i = 0; i < 3; ++i) {
    r.predicted_velocity_mps[i] =
        prediction_steps_ > 0 ? prediction_[static_cast<std::size_t>(h)][i] : 0.0f;
  }
  if (guard_ != nullptr) {
    r.guard_weight = guard_->state().mean_weight;
    r.guard_fallback = guard_->state().fallback ? 1 : 0;
    r.guard_risk_scale = guard_->state().risk_scale;
  }
  if (reference_ != nullptr) {
    const ctrl::Vec3 ref = reference_->velocity_mps();
    for (std::size_t i = 0; i < 3; ++i) r.reference_velocity_mps[i] = static_cast<float>(ref[i]);
  }
  r.base_command = {static_cast<float>(c.twist_cmd.vx_mps), static_cast<float>(c.twist_cmd.vy_mps),
                    static_cast<float>(c.twist_cmd.wz_radps)};
  r.base_measured = {static_cast<float>(e.base_twist.vx_mps),
                     static_cast<float>(e.base_twist.vy_mps),
                     static_cast<float>(e.base_twist.wz_radps)};
  for (std::size_t w = 0; w < hal::kWheels; ++w) {
    r.wheel_command_radps[w] = static_cast<float>(s.wheels.velocity_radps[w]);
  }
  if (safety_.state() != ctrl::SafetyState::running) r.interaction_force_n = {0.0f, 0.0f};
  for (std::size_t a = 0; a < hal::kArms; ++a)
    r.max_abs_effort_nm[a] = max_abs(frame_.arm[a].effort_nm);
  r.safety_state = static_cast<std::uint8_t>(s.state);
  r.intent_used = c.feedforward_used ? 1 : 0;
  r.tank_energy_j = static_cast<float>(c.tank.energy_j);
  r.tank_scale = static_cast<float>(c.tank.scale);
  r.lift_m = static_cast<float>(c.lift_m);
  r.force_z_n =
      e.forces_valid ? static_cast<float>(e.gripper_force_n[0][2] + e.gripper_force_n[1][2]) : 0.0f;
  r.fault_count = static_cast<std::uint32_t>(safety_.fault_count());
  r.wakeup_latency_us = static_cast<float>(static_cast<double>(t.wakeup_latency_ns) * 1e-3);
  r.prev_compute_us = static_cast<float>(static_cast<double>(t.last_compute_ns) * 1e-3);
  r.overruns = static_cast<std::uint32_t>(t.overruns);
}

}  // namespace tandem::app
