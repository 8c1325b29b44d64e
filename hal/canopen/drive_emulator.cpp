#include "hal/canopen/drive_emulator.hpp"

#include <cmath>

namespace tandem::canopen {
namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr double kMaxStepS = 0.001;  // integration sub-step: keeps the lag exact enough

double clamp_abs(double v, double limit) {
  return v > limit ? limit : (v < -limit ? -limit : v);
}

}  // namespace

DriveEmulator::DriveEmulator(std::uint8_t node_id, hal::CanBus& bus, const DriveParams& params)
    : node_(node_id), bus_(bus), params_(params) {
  reset_application();
  reset_pdos();
}

void DriveEmulator::reset_application() {
  controlword_ = 0;
  mode_ = 0;
  target_units_ = 0;
  target_torque_ = 0;
  target_position_ = 0;
  max_torque_ = params_.joint_max_torque_per_mille;
  torque_actual_ = 0;
  error_register_ = 0;
  abort_connection_ = kAbortConnectionDefault;
  clear_pending_rpdos();
  state_ = DriveState::not_ready_to_switch_on;
}

void DriveEmulator::reset_communication(std::int64_t now_ns) {
  // The master's connection ends here: the reaction comes before the 0x1xxx objects reset.
  if (state_ == DriveState::operation_enabled) abort_connection_reaction(kEmcyCommunication);
  producer_hb_ms_ = 0;
  consumer_hb_ = 0;
  comm_error_ = kCommErrorDefault;
  consumer_armed_ = false;
  consumer_timed_out_ = false;
  reset_pdos();  // 0x1400..0x1A01 are communication objects too
  booted_ = false;
  nmt_ = NmtState::boot_up;
  boot_at_ns_ = now_ns + params_.boot_delay_ns;
}

void DriveEmulator::power_cycle(std::int64_t now_ns) {
  killed_ = false;
  heartbeat_enabled_ = true;
  reset_application();
  reset_communication(now_ns);
}

void DriveEmulator::send(const hal::CanFrame& f) {
  if (killed_) return;
  if (bus_.send(f) == hal::SendResult::sent) {
    ++counters_.frames_out;
  } else {
    ++counters_.send_failures;
  }
}

void DriveEmulator::send_emcy(std::uint16_t code, std::uint8_t reg) {
  last_emcy_ = code;
  if (!booted_ || nmt_ == NmtState::stopped) return;
  Emcy e;
  e.node = node_;
  e.error_code = code;
  e.error_register = reg;
  ++counters_.emcys;
  send(encode_emcy(e));
}

std::uint16_t DriveEmulator::statusword() const {
  std::uint16_t s = encode_statusword(state_);
  if (!booted_ && state_ == DriveState::not_ready_to_switch_on) return s;
  s = static_cast<std::uint16_t>(s | sw::kRemote);
  if (params_.kind == DriveKind::velocity && state_ == DriveState::operation_enabled &&
      std::fabs(velocity_radps_ - target_radps_) < params_.stopped_threshold_radps * 10.0)
    s = static_cast<std::uint16_t>(s | sw::kTargetReached);
  return s;
}

void DriveEmulator::set_encoder_frozen(bool on) {
  if (on && !encoder_frozen_) frozen_position_units_ = position_units();
  encoder_frozen_ = on;
}

std::int32_t DriveEmulator::velocity_units() const {
  if (encoder_frozen_) return 0;
  if (params_.kind == DriveKind::joint) return position_increments(joint_axis(), velocity_radps_);
  return to_drive_units(velocity_radps_, params_.velocity_unit_radps);
}
std::int32_t DriveEmulator::position_units() const {
  if (encoder_frozen_) return frozen_position_units_;
  if (params_.kind == DriveKind::joint) return position_increments(joint_axis(), position_rad_);
  return to_drive_units(position_rad_, params_.position_unit_rad);
}

void DriveEmulator::inject_fault(std::uint16_t emcy_code, std::uint8_t error_register,
                                 bool persistent) {
  fault_persistent_ = fault_persistent_ || persistent;
  enter_fault(emcy_code, error_register);
}

void DriveEmulator::clear_fault_cause() {
  fault_persistent_ = false;
}

void DriveEmulator::enter_fault(std::uint16_t code, std::uint8_t reg) {
  if (state_ == DriveState::fault || state_ == DriveState::fault_reaction_active) return;
  error_register_ = static_cast<std::uint8_t>(reg | kErrRegGeneric);
  state_ = DriveState::fault_reaction_active;
  send_emcy(code, error_register_);
}

void DriveEmulator::abort_connection_reaction(std::uint16_t emcy_code) {
  switch (abort_connection_) {
    case AbortConnection::fault_signal:
      enter_fault(emcy_code, kErrRegCommunication);
      return;
    case AbortConnection::disable_voltage:
      state_ = next_state(state_, cw::kDisableVoltage, false, false);
      return;
    case AbortConnection::quick_stop:
      state_ = next_state(state_, cw::kQuickStop, false, false);
      return;
    case AbortConnection::no_action:
      return;
  }
}

void DriveEmulator::on_consumer_timeout() {
  consumer_timed_out_ = true;
  ++counters_.heartbeat_timeouts;
  if (abort_connection_ == AbortConnection::fault_signal) {
    enter_fault(kEmcyHeartbeat, kErrRegCommunication);  // its EMCY is the heartbeat event's
  } else {
    // CiA 301 signals the heartbeat event whatever the power stage does about it.
    error_register_ =
        static_cast<std::uint8_t>(error_register_ | kErrRegGeneric | kErrRegCommunication);
    send_emcy(kEmcyHeartbeat, error_register_);
    abort_connection_reaction(kEmcyHeartbeat);
  }
  if (comm_error_ == CommErrorBehaviour::pre_operational && nmt_ == NmtState::operational) {
    nmt_ = NmtState::pre_operational;
    clear_pending_rpdos();
  } else if (comm_error_ == CommErrorBehaviour::stopped) {
    nmt_ = NmtState::stopped;
    clear_pending_rpdos();
  }
}

void DriveEmulator::on_consumer_heartbeat() {
  if (!consumer_timed_out_) return;
  consumer_timed_out_ = false;
  // A fault keeps its error register until the fault reset; otherwise the error is gone now.
  const bool in_fault = state_ == DriveState::fault || state_ == DriveState::fault_reaction_active;
  if (!in_fault && (error_register_ & kErrRegCommunication) != 0) {
    error_register_ = 0;
    send_emcy(kEmcyNoError, 0);
  }
}

void DriveEmulator::apply_controlword(std::uint16_t c) {
  const bool edge = (c & cw::kFaultResetBit) != 0 && (controlword_ & cw::kFaultResetBit) == 0;
  const bool cause = fault_persistent_ || consumer_timed_out_;
  const DriveState next = next_state(state_, c, edge, cause);
  if (state_ == DriveState::fault && next != DriveState::fault) {
    error_register_ = 0;
    send_emcy(kEmcyNoError, 0);  // "error reset": the master clears its pending EMCY
  }
  state_ = next;
  controlword_ = c;
}

void DriveEmulator::on_frame(const hal::CanFrame& f, std::int64_t now_ns) {
  if (killed_ || !booted_) return;
  ++counters_.frames_in;
  // RPDOs first: their COB-IDs are configurable, so classify() cannot tell them.
  if (nmt_ == NmtState::operational && receive_rpdo(f)) return;
  const CobId c = classify(f);
  switch (c.kind) {
    case FrameKind::nmt:
      handle_nmt(f, now_ns);
      return;
    case FrameKind::sync:
      if (nmt_ == NmtState::operational && decode_sync(f) == DecodeError::ok) handle_sync();
      return;
    case FrameKind::sdo_request:
      if (c.node == node_ && (nmt_ == NmtState::pre_operational || nmt_ == NmtState::operational))
        handle_sdo(f);
      return;
    case FrameKind::heartbeat: {
      const auto producer = static_cast<std::uint8_t>((consumer_hb_ >> 16) & 0x7F);
      const std::uint32_t timeout_ms = consumer_hb_ & 0xFFFF;
      if (producer == 0 || timeout_ms == 0 || c.node != producer) return;
      Heartbeat h;
      if (decode_heartbeat(f, h) != DecodeError::ok) {
        ++counters_.malformed;
        return;
      }
      consumer_armed_ = true;
      consumer_last_ns_ = now_ns;
      on_consumer_heartbeat();
      return;
    }
    default:
      return;  // other nodes' traffic
  }
}

void DriveEmulator::handle_nmt(const hal::CanFrame& f, std::int64_t now_ns) {
  NmtMessage m;
  if (decode_nmt(f, m) != DecodeError::ok) {
    ++counters_.malformed;
    return;
  }
  if (m.node != 0 && m.node != node_) return;
  switch (m.command) {
    case NmtCommand::start:
      nmt_ = NmtState::operational;
      break;
    case NmtCommand::stop:
    case NmtCommand::enter_pre_operational:
      // Without PDOs the drive is cut off from its master while the power stage may run.
      if (state_ == DriveState::operation_enabled) abort_connection_reaction(kEmcyCommunication);
      nmt_ = m.command == NmtCommand::stop ? NmtState::stopped : NmtState::pre_operational;
      clear_pending_rpdos();
      break;
    case NmtCommand::reset_node:
      reset_application();
      reset_communication(now_ns);
      break;
    case NmtCommand::reset_communication:
      reset_communication(now_ns);
      break;
  }
}

void DriveEmulator::handle_sync() {
  ++counters_.syncs;
  // Every pending synchronous RPDO's objects, then the last controlword among them: a target
  // is in place when the command that enables its use takes effect.
  bool have_cw = false;
  std::uint16_t c = 0;
  for (int i = 0; i < kEmulatorPdos; ++i) {
    PdoSlot& s = rpdo_[static_cast<std::size_t>(i)];
    if (!s.pending) continue;
    s.pending = false;
    std::uint16_t slot_cw = 0;
    apply_rpdo_values(i, &slot_cw);
    if (find_entry(s.config, 0x6040) >= 0) {
      have_cw = true;
      c = slot_cw;
    }
  }
  if (have_cw) apply_controlword(c);
  // Sampled after applying, so a controlword shows its effect in the same cycle's TPDO.
  send_tpdos();
}

void DriveEmulator::handle_sdo(const hal::CanFrame& f) {
  ++counters_.sdo_requests;
  SdoRequest r;
  const DecodeError e = decode_sdo_request(f, r);
  if (e == DecodeError::wrong_length || e == DecodeError::bad_frame_type) {
    ++counters_.malformed;
    return;
  }
  if (e != DecodeError::ok) {
    ++counters_.sdo_aborts;
    send(encode_sdo_abort(node_, get_u16(&f.data[1]), f.data[3], sdo_abort::kUnknownCommand, true));
    return;
  }
  if (r.kind == SdoKind::abort) return;  // the client gave up; nothing to answer
  std::uint32_t abort = 0;
  if (r.kind == SdoKind::upload) {
    std::uint32_t value = 0;
    std::uint8_t size = 0;
    abort = sdo_read(r.index, r.subindex, value, size);
    if (abort == 0) {
      send(encode_sdo_upload_response(node_, r.index, r.subindex, value, size));
      return;
    }
  } else {
    abort = sdo_write(r.index, r.subindex, r.value, r.size);
    if (abort == 0) {
      send(encode_sdo_download_response(node_, r.index, r.subindex));
      return;
    }
  }
  ++counters_.sdo_aborts;
  send(encode_sdo_abort(node_, r.index, r.subindex, abort, true));
}

void DriveEmulator::advance_to(std::int64_t now_ns) {
  if (!started_) {
    started_ = true;
    now_ns_ = now_ns;
    boot_at_ns_ = now_ns + params_.boot_delay_ns;
  }
  if (now_ns > now_ns_) {
    integrate(static_cast<double>(now_ns - now_ns_) * 1e-9);
    now_ns_ = now_ns;
  }
  check_timers(now_ns);
}

void DriveEmulator::integrate(double dt_s) {
  if (params_.kind == DriveKind::joint) {
    integrate_joint(dt_s);
    return;
  }
  const bool mode_ok = mode_ == static_cast<std::int8_t>(OperationMode::profile_velocity) ||
                       mode_ == static_cast<std::int8_t>(OperationMode::cyclic_sync_velocity);
  const bool enabled = state_ == DriveState::operation_enabled && mode_ok && !killed_;
  const bool ramping = !killed_ && (state_ == DriveState::quick_stop_active ||
                                    state_ == DriveState::fault_reaction_active);
  target_radps_ = enabled
                      ? clamp_abs(static_cast<double>(target_units_) * params_.velocity_unit_radps,
                                  params_.max_velocity_radps)
                      : 0.0;
  double left = dt_s;
  while (left > 0.0) {
    const double h = left < kMaxStepS ? left : kMaxStepS;
    left -= h;
    const double v0 = velocity_radps_;
    double dv = 0.0;
    if (ramping) {
      dv = clamp_abs(-v0, params_.quick_stop_decel_radps2 * h);
    } else {
      // Unpowered states coast down with the same lag: a crude stand-in for friction.
      const double lag = (target_radps_ - v0) * (1.0 - std::exp(-h / params_.time_constant_s));
      dv = clamp_abs(lag, params_.max_accel_radps2 * h);
    }
    velocity_radps_ = v0 + dv;
    position_rad_ += 0.5 * (v0 + velocity_radps_) * h;
  }
}

void DriveEmulator::check_timers(std::int64_t now_ns) {
  const bool stopped = std::fabs(velocity_radps_) < params_.stopped_threshold_radps;
  if (state_ == DriveState::quick_stop_active && stopped) state_ = DriveState::switch_on_disabled;
  if (state_ == DriveState::fault_reaction_active && stopped) state_ = DriveState::fault;
  if (killed_) return;
  if (!booted_) {
    if (now_ns < boot_at_ns_) return;
    booted_ = true;
    nmt_ = NmtState::pre_operational;
    if (state_ == DriveState::not_ready_to_switch_on) {  // T1 after self-test
      state_ = fault_persistent_ ? DriveState::fault : DriveState::switch_on_disabled;
    }
    send(encode_heartbeat(node_, NmtState::boot_up));
    next_hb_ns_ = now_ns + static_cast<std::int64_t>(producer_hb_ms_) * kMs;
    return;
  }
  if (heartbeat_enabled_ && producer_hb_ms_ > 0 && now_ns >= next_hb_ns_) {
    send(encode_heartbeat(node_, nmt_));
    const std::int64_t period = static_cast<std::int64_t>(producer_hb_ms_) * kMs;
    next_hb_ns_ += period;
    if (next_hb_ns_ <= now_ns) next_hb_ns_ = now_ns + period;  // no burst after a pause
  }
  const std::int64_t timeout_ns = static_cast<std::int64_t>(consumer_hb_ & 0xFFFF) * kMs;
  if (consumer_armed_ && timeout_ns > 0 && !consumer_timed_out_ &&
      now_ns - consumer_last_ns_ > timeout_ns) {
    on_consumer_timeout();
  }
}

}  // namespace tandem::canopen
