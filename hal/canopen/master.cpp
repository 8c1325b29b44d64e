#include "hal/canopen/master.hpp"

#include <cmath>
#include <cstdio>

namespace tandem::canopen {
namespace {

constexpr std::int64_t kMs = 1'000'000;

std::string node_prefix(std::uint8_t node, int wheel) {
  char b[48];
  std::snprintf(b, sizeof b, "CANopen node %u (wheel %d): ", static_cast<unsigned>(node), wheel);
  return b;
}

std::string hex(std::uint32_t v, int digits) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%0*X", digits, static_cast<unsigned>(v));
  return b;
}

std::string sdo_failure(std::uint8_t node, int wheel, const char* what, std::uint16_t index,
                        std::uint8_t sub, const SdoResult& r) {
  std::string s = node_prefix(node, wheel) + what + " (object " + hex(index, 4) + ":" +
                  hex(sub, 2) + ") failed: " + r.detail();
  if (r.error == SdoError::aborted) s += " (abort code " + hex(r.abort_code, 8) + ")";
  return s;
}

// A configuration value as a message shows it: the number and what it means.
std::string describe_value(std::uint16_t index, std::uint32_t v) {
  switch (index) {
    case 0x6007: {
      const auto code = static_cast<std::int16_t>(v & 0xFFFF);
      return std::to_string(code) + " (" + to_string(static_cast<AbortConnection>(code)) + ")";
    }
    case 0x1029:
      return std::to_string(v & 0xFF) + " (" +
             to_string(static_cast<CommErrorBehaviour>(v & 0xFF)) + ")";
    case 0x1016:
      return hex(v, 8) + " (node " + std::to_string((v >> 16) & 0x7F) + ", " +
             std::to_string(v & 0xFFFF) + " ms)";
    default:
      return std::to_string(v);
  }
}

const char* mode_name(OperationMode m) {
  return m == OperationMode::cyclic_sync_velocity ? "cyclic synchronous velocity"
                                                  : "profile velocity";
}

bool config_error(const MasterConfig& c, std::string& error) {
  for (int i = 0; i < hal::kWheels; ++i) {
    const std::uint8_t n = c.node_ids[static_cast<std::size_t>(i)];
    if (n < 1 || n > kMaxNodeId) {
      error = "MasterConfig.node_ids[" + std::to_string(i) + "] = " + std::to_string(n) +
              ": expected 1..127";
      return true;
    }
    for (int j = 0; j < i; ++j) {
      if (c.node_ids[static_cast<std::size_t>(j)] == n) {
        error = "MasterConfig.node_ids[" + std::to_string(i) + "] = " + std::to_string(n) +
                ": expected distinct node ids (same as node_ids[" + std::to_string(j) + "])";
        return true;
      }
    }
    if (n == c.master_node_id) {
      error = "MasterConfig.master_node_id = " + std::to_string(n) +
              ": expected an id no drive uses (node_ids[" + std::to_string(i) + "])";
      return true;
    }
    const int p = c.polarity[static_cast<std::size_t>(i)];
    if (p != 1 && p != -1) {
      error = "MasterConfig.polarity[" + std::to_string(i) + "] = " + std::to_string(p) +
              ": expected +1 or -1";
      return true;
    }
  }
  if (c.master_node_id < 1 || c.master_node_id > kMaxNodeId) {
    error =
        "MasterConfig.master_node_id = " + std::to_string(c.master_node_id) + ": expected 1..127";
    return true;
  }
  if (!(c.velocity_unit_radps > 0.0) || !(c.position_unit_rad > 0.0)) {
    error = "MasterConfig.velocity_unit_radps / position_unit_rad: expected > 0";
    return true;
  }
  if (c.max_rx_frames_per_read < 16) {
    error = "MasterConfig.max_rx_frames_per_read = " + std::to_string(c.max_rx_frames_per_read) +
            ": expected >= 16 (four drives send ~12 frames per period)";
    return true;
  }
  if (c.sdo_timeout_ns <= 0 || c.boot_timeout_ns <= 0 || c.poll_ns <= 0) {
    error = "MasterConfig.sdo_timeout_ns / boot_timeout_ns / poll_ns: expected > 0";
    return true;
  }
  if (c.sync_period_ns <= 0 || c.tpdo_stale_ns <= c.sync_period_ns) {
    error = "MasterConfig.tpdo_stale_ns = " + std::to_string(c.tpdo_stale_ns) +
            ": expected more than sync_period_ns = " + std::to_string(c.sync_period_ns) + " (> 0)";
    return true;
  }
  if (c.drive_heartbeat_ms > 0 &&
      c.drive_heartbeat_timeout_ns <= static_cast<std::int64_t>(c.drive_heartbeat_ms) * kMs) {
    error = "MasterConfig.drive_heartbeat_timeout_ns = " +
            std::to_string(c.drive_heartbeat_timeout_ns) +
            ": expected more than drive_heartbeat_ms = " + std::to_string(c.drive_heartbeat_ms) +
            " ms";
    return true;
  }
  if (c.master_heartbeat_ms > 0 && c.drive_consumer_timeout_ms < 2 * c.master_heartbeat_ms) {
    error =
        "MasterConfig.drive_consumer_timeout_ms = " + std::to_string(c.drive_consumer_timeout_ms) +
        ": expected at least 2 x master_heartbeat_ms = " +
        std::to_string(2 * c.master_heartbeat_ms) +
        " (one lost heartbeat must not stop the drives)";
    return true;
  }
  return false;
}

}  // namespace

CanopenWheelBase::CanopenWheelBase(hal::CanBus& bus, hal::Clock& clock, const MasterConfig& config)
    : bus_(bus),
      clock_(clock),
      config_(config),
      sdo_(bus, clock, config.sdo_timeout_ns, config.poll_ns) {
  sdo_.set_retries(config.sdo_retries);
  sdo_.set_sink(this);
  if (config_.tpdo_stale_ns <= 0) config_.tpdo_stale_ns = config_.sync_period_ns * 5 / 2;
  for (int i = 0; i < hal::kWheels; ++i) {
    Drive& d = drives_[static_cast<std::size_t>(i)];
    d.node = config_.node_ids[static_cast<std::size_t>(i)];
    d.psm = PowerStateMachine(config_.fault_reset_retry_ns);
  }
}

int CanopenWheelBase::wheel_of(std::uint8_t node) const {
  if (node == 0) return -1;
  for (int i = 0; i < hal::kWheels; ++i) {
    if (drives_[static_cast<std::size_t>(i)].node == node) return i;
  }
  return -1;
}

void CanopenWheelBase::on_frame(const hal::CanFrame& f) {
  ++counters_.rx_frames;
  const CobId c = classify(f);
  const int w = wheel_of(c.node);
  const std::int64_t stamp = f.stamp_ns != 0 ? f.stamp_ns : clock_.now_ns();
  const bool per_drive = c.kind == FrameKind::tpdo1 || c.kind == FrameKind::tpdo2 ||
                         c.kind == FrameKind::heartbeat || c.kind == FrameKind::emcy;
  if (!per_drive || w < 0) {
    ++counters_.unknown;  // other traffic, late SDO answers, nodes we do not own
    if (foreign_ != nullptr) foreign_->on_frame(f);  // e.g. the operator's input node
    return;
  }
  Drive& d = drives_[static_cast<std::size_t>(w)];
  std::uint8_t node = 0;
  switch (c.kind) {
    case FrameKind::tpdo1: {
      VelocityTpdo1 p;
      if (decode_tpdo1(f, node, p) != DecodeError::ok) break;
      ++counters_.tpdo1;
      d.tpdo1_seen = true;
      d.last_tpdo1_ns = stamp;
      d.statusword = p.statusword;
      d.velocity_units = p.velocity_actual;
      return;
    }
    case FrameKind::tpdo2: {
      VelocityTpdo2 p;
      if (decode_tpdo2(f, node, p) != DecodeError::ok) break;
      ++counters_.tpdo2;
      d.position_units = p.position_actual;
      return;
    }
    case FrameKind::heartbeat: {
      Heartbeat h;
      if (decode_heartbeat(f, h) != DecodeError::ok) break;
      ++counters_.heartbeats;
      if (h.state == NmtState::boot_up) {
        d.booted = true;
        if (started_) {
          d.rebooted = true;  // its configuration (0x6060, 0x6007, 0x1016, 0x1017, 0x1029) is gone
          ++counters_.boot_ups;
        }
      }
      d.heartbeat_seen = true;
      d.last_heartbeat_ns = stamp;
      d.nmt = h.state;
      return;
    }
    case FrameKind::emcy: {
      Emcy e;
      if (decode_emcy(f, e) != DecodeError::ok) break;
      ++counters_.emcys;
      d.emcy_code = e.error_code;
      d.error_register = e.error_register;
      d.emcy_pending = e.error_code != kEmcyNoError;
      return;
    }
    default:
      return;
  }
  ++counters_.malformed;
}

void CanopenWheelBase::drain() {
  hal::CanFrame f;
  while (bus_.receive(f)) on_frame(f);
}

void CanopenWheelBase::drain_bounded() {
  hal::CanFrame f;
  for (int n = 0; n < config_.max_rx_frames_per_read; ++n) {
    if (!bus_.receive(f)) return;
    on_frame(f);
  }
  ++counters_.rx_budget_hits;
}

bool CanopenWheelBase::all_booted() const {
  for (const Drive& d : drives_) {
    if (!d.booted) return false;
  }
  return true;
}

bool CanopenWheelBase::all_operational() const {
  for (const Drive& d : drives_) {
    if (d.nmt != NmtState::operational) return false;
  }
  return true;
}

bool CanopenWheelBase::wait_for(std::int64_t timeout_ns, bool (CanopenWheelBase::*done)() const) {
  const std::int64_t deadline = clock_.now_ns() + timeout_ns;
  for (;;) {
    drain();
    if ((this->*done)()) return true;
    const std::int64_t now = clock_.now_ns();
    if (now >= deadline) return false;
    clock_.sleep_until_ns(now + config_.poll_ns < deadline ? now + config_.poll_ns : deadline);
  }
}

bool CanopenWheelBase::write_verified(int w, const char* what, std::uint16_t index,
                                      std::uint8_t sub, std::uint32_t value, std::uint8_t size,
                                      std::string& error) {
  const std::uint8_t n = drives_[static_cast<std::size_t>(w)].node;
  const std::string object = "object " + hex(index, 4) + ":" + hex(sub, 2);
  const auto failed = [&](const char* step, const SdoResult& r) {
    error = node_prefix(n, w) + step + " of the " + what + " (" + object +
            ") = " + describe_value(index, value) + " failed: " + r.detail();
    if (r.error == SdoError::aborted) error += " (abort code " + hex(r.abort_code, 8) + ")";
    return false;
  };
  SdoResult r = sdo_.download(n, index, sub, value, size);
  if (!r.ok()) return failed("SDO download", r);
  std::uint32_t back = 0;
  r = sdo_.upload(n, index, sub, back, size);
  if (!r.ok()) return failed("SDO upload (read-back)", r);
  // A drive may take a write and keep another value (clamped, or overridden by its own
  // parameter set): only the value read back is the drive's behaviour.
  const std::uint32_t mask = size >= 4 ? 0xFFFFFFFFU : (1U << (8U * size)) - 1U;
  if ((back & mask) != (value & mask)) {
    error = node_prefix(n, w) + object + " (" + what + "): wrote " + describe_value(index, value) +
            ", read back " + describe_value(index, back & mask);
    return false;
  }
  return true;
}

bool CanopenWheelBase::configure_drive(int w, std::string& error) {
  const std::uint8_t n = drives_[static_cast<std::size_t>(w)].node;
  std::uint32_t v = 0;
  SdoResult r = sdo_.upload(n, 0x1000, 0, v, 4);
  if (!r.ok()) {
    error = sdo_failure(n, w, "SDO upload of the device type", 0x1000, 0, r);
    return false;
  }
  if ((v & 0xFFFF) != kProfileNumber402) {
    error = node_prefix(n, w) + "object 0x1000 device type = " + hex(v, 8) +
            ", expected a CiA 402 drive (low 16 bits 0x0192)";
    return false;
  }
  const auto mode = static_cast<std::uint8_t>(config_.mode);
  r = sdo_.download(n, 0x6060, 0, mode, 1);
  if (!r.ok()) {
    error = sdo_failure(n, w, "SDO download of the mode of operation", 0x6060, 0, r);
    return false;
  }
  r = sdo_.upload(n, 0x6061, 0, v, 1);
  if (!r.ok()) {
    error = sdo_failure(n, w, "SDO upload of the mode display", 0x6061, 0, r);
    return false;
  }
  if ((v & 0xFF) != mode) {
    error = node_prefix(n, w) + "object 0x6061 mode display = " + std::to_string(v & 0xFF) +
            ", expected " + std::to_string(mode) + " (" + mode_name(config_.mode) + ")";
    return false;
  }
  r = sdo_.download(n, 0x1017, 0, config_.drive_heartbeat_ms, 2);
  if (!r.ok()) {
    error = sdo_failure(n, w, "SDO download of the producer heartbeat time", 0x1017, 0, r);
    return false;
  }
  // The reaction before the consumer that triggers it.
  const auto abort_code = static_cast<std::uint16_t>(config_.abort_connection);
  if (!write_verified(w, "abort connection option code", 0x6007, 0, abort_code, 2, error))
    return false;
  const auto comm_error = static_cast<std::uint8_t>(config_.comm_error);
  if (!write_verified(w, "error behaviour on a communication error", 0x1029, 1, comm_error, 1,
                      error))
    return false;
  const std::uint32_t consumer = config_.master_heartbeat_ms == 0
                                     ? 0U
                                     : (static_cast<std::uint32_t>(config_.master_node_id) << 16) |
                                           config_.drive_consumer_timeout_ms;
  return write_verified(w, "consumer heartbeat time", 0x1016, 1, consumer, 4, error);
}

bool CanopenWheelBase::start(std::string& error) {
  started_ = false;
  if (config_error(config_, error)) return false;
  for (Drive& d : drives_) {
    const std::uint8_t node = d.node;
    d = Drive{};
    d.node = node;
    d.psm = PowerStateMachine(config_.fault_reset_retry_ns);
  }
  drain();  // whatever was pending belongs to before the reset
  const NmtCommand reset =
      config_.reset_node ? NmtCommand::reset_node : NmtCommand::reset_communication;
  if (bus_.send(encode_nmt(reset, 0)) != hal::SendResult::sent) {
    error = std::string("CANopen start-up: NMT ") + to_string(reset) +
            " could not be sent (bus state " + hal::to_string(bus_.state()) + ")";
    return false;
  }
  if (!wait_for(config_.boot_timeout_ns, &CanopenWheelBase::all_booted)) {
    for (int w = 0; w < hal::kWheels; ++w) {
      const Drive& d = drives_[static_cast<std::size_t>(w)];
      if (d.booted) continue;
      error = node_prefix(d.node, w) + "no boot-up message (COB-ID " +
              hex(kCobHeartbeat + d.node, 3) + ") within " +
              std::to_string(config_.boot_timeout_ns / kMs) + " ms after NMT " + to_string(reset);
      return false;
    }
  }
  for (int w = 0; w < hal::kWheels; ++w) {
    if (!configure_drive(w, error)) return false;
  }
  if (bus_.send(encode_nmt(NmtCommand::start, 0)) != hal::SendResult::sent) {
    error = std::string("CANopen start-up: NMT start could not be sent (bus state ") +
            hal::to_string(bus_.state()) + ")";
    return false;
  }
  if (config_.drive_heartbeat_ms > 0 &&
      !wait_for(config_.boot_timeout_ns, &CanopenWheelBase::all_operational)) {
    for (int w = 0; w < hal::kWheels; ++w) {
      const Drive& d = drives_[static_cast<std::size_t>(w)];
      if (d.nmt == NmtState::operational) continue;
      error = node_prefix(d.node, w) + "heartbeat reports NMT state " +
              (d.heartbeat_seen ? to_string(d.nmt) : "none") + " " +
              std::to_string(config_.boot_timeout_ns / kMs) +
              " ms after NMT start, expected operational";
      return false;
    }
  }
  if (config_.drive_heartbeat_ms == 0) {
    for (Drive& d : drives_) d.nmt = NmtState::operational;  // assumed: no heartbeat to tell
  }
  started_ = true;
  next_master_hb_ns_ = clock_.now_ns();
  last_write_ns_ = 0;
  return true;
}

hal::Status CanopenWheelBase::read(hal::WheelBaseState& out) {
  drain_bounded();
  const std::int64_t now = clock_.now_ns();
  // The reading is as old as its oldest wheel: the newest TPDO1 of the drive heard from last
  // (0 before every drive has sent one), so the monitor's max_base_age_ms means what it says.
  out.stamp_ns = now;
  for (const Drive& d : drives_)
    out.stamp_ns = std::min(out.stamp_ns, d.tpdo1_seen ? d.last_tpdo1_ns : 0);
  hal::Status status = started_ ? hal::Status::ok : hal::Status::failed;
  const hal::BusState bs = bus_.state();
  if (bs == hal::BusState::bus_off || bs == hal::BusState::down) status = hal::Status::failed;
  for (int w = 0; w < hal::kWheels; ++w) {
    const auto i = static_cast<std::size_t>(w);
    const Drive& d = drives_[i];
    const double sign = config_.polarity[i];
    out.velocity_radps[i] = sign * d.velocity_units * config_.velocity_unit_radps;
    out.position_rad[i] = sign * d.position_units * config_.position_unit_rad;
    hal::DriveStatus& s = out.drive[i];
    s.statusword = d.statusword;
    s.state = d.tpdo1_seen ? decode_statusword(d.statusword) : hal::DriveState::unknown;
    const bool hb_fresh =
        config_.drive_heartbeat_ms == 0 ||
        (d.heartbeat_seen && now - d.last_heartbeat_ns <= config_.drive_heartbeat_timeout_ns);
    s.heartbeat_ok = started_ && hb_fresh && !d.rebooted && d.nmt == NmtState::operational;
    s.emcy_pending = d.emcy_pending;
    s.emcy_code = d.emcy_code;
    s.error_register = d.error_register;
    s.last_tpdo_ns = d.last_tpdo1_ns;
    if (!s.heartbeat_ok) {
      status = hal::Status::failed;
    } else if ((!d.tpdo1_seen || now - d.last_tpdo1_ns > config_.tpdo_stale_ns) &&
               status == hal::Status::ok) {
      status = hal::Status::stale;
    }
  }
  return status;
}

void CanopenWheelBase::send_counted(const hal::CanFrame& f, int& failures) {
  if (bus_.send(f) != hal::SendResult::sent) {
    ++failures;
    ++counters_.tx_failed;
  }
}

hal::Status CanopenWheelBase::write(const hal::WheelCommand& cmd) {
  if (!started_) return hal::Status::failed;
  const std::int64_t now = clock_.now_ns();
  // SYNC goes out once per write(): a gap of two periods means the drives saw a late SYNC.
  if (last_write_ns_ != 0 && now - last_write_ns_ > 2 * config_.sync_period_ns)
    ++counters_.late_writes;
  last_write_ns_ = now;
  hal::Status status = hal::Status::ok;
  std::array<double, hal::kWheels> v = cmd.velocity_radps;
  for (double x : v) {
    if (!std::isfinite(x)) {
      v.fill(0.0);
      status = hal::Status::invalid_arg;
      break;
    }
  }
  for (double& x : v) {
    // A relative tolerance: a command scaled to exactly the limit may round 1 ulp above it.
    if (std::fabs(x) > config_.max_velocity_radps * (1.0 + 1e-9)) {
      x = x > 0.0 ? config_.max_velocity_radps : -config_.max_velocity_radps;
      status = hal::Status::invalid_arg;
    }
  }
  int failures = 0;
  for (int w = 0; w < hal::kWheels; ++w) {
    const auto i = static_cast<std::size_t>(w);
    Drive& d = drives_[i];
    VelocityRpdo p;
    p.controlword = d.psm.step(cmd.request, d.tpdo1_seen ? d.statusword : 0, now);
    // A velocity reaches the drive only while it is enabled: no jump when it gets enabled.
    const bool enabled = d.tpdo1_seen &&
                         decode_statusword(d.statusword) == hal::DriveState::operation_enabled &&
                         cmd.request == hal::DriveRequest::enable;
    p.target_velocity =
        enabled ? to_drive_units(config_.polarity[i] * v[i], config_.velocity_unit_radps) : 0;
    send_counted(encode_rpdo1(d.node, p), failures);
  }
  send_counted(encode_sync(), failures);
  ++counters_.syncs;
  if (config_.master_heartbeat_ms > 0 && now >= next_master_hb_ns_) {
    send_counted(encode_heartbeat(config_.master_node_id, NmtState::operational), failures);
    const std::int64_t period = static_cast<std::int64_t>(config_.master_heartbeat_ms) * kMs;
    next_master_hb_ns_ += period;
    if (next_master_hb_ns_ <= now) next_master_hb_ns_ = now + period;
  }
  return failures > 0 ? hal::Status::failed : status;
}

int CanopenWheelBase::send_quick_stop_all(hal::CanBus& bus, const MasterConfig& config) {
  int failed = 0;
  for (std::uint8_t node : config.node_ids) {
    if (bus.send(encode_rpdo1(node, {cw::kQuickStop, 0})) != hal::SendResult::sent) ++failed;
  }
  if (bus.send(encode_sync()) != hal::SendResult::sent) ++failed;
  return failed;
}

int CanopenWheelBase::send_nmt_stop_all(hal::CanBus& bus) {
  return bus.send(encode_nmt(NmtCommand::stop, 0)) == hal::SendResult::sent ? 0 : 1;
}

}  // namespace tandem::canopen
