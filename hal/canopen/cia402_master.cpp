#include "hal/canopen/cia402_master.hpp"

#include <cstdio>

namespace tandem::canopen {
namespace {

constexpr std::int64_t kMs = 1'000'000;

std::string hex(std::uint32_t v, int digits) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%0*X", digits, static_cast<unsigned>(v));
  return b;
}

// A configuration value as a message shows it: the number and what it means.
std::string describe_value(std::uint16_t index, std::uint8_t sub, std::uint32_t v) {
  const bool pdo_comm = (index >= 0x1400 && index < 0x1600) || (index >= 0x1800 && index < 0x1A00);
  const bool pdo_map = (index >= 0x1600 && index < 0x1800) || (index >= 0x1A00 && index < 0x1C00);
  if (pdo_comm && sub == 1) {
    return hex(v, 8) + ((v & kPdoCobInvalid) != 0
                            ? " (not valid)"
                            : " (valid, CAN-id " + hex(v & kPdoCobIdMask, 3) + ")");
  }
  if (pdo_map && sub >= 1) {
    const PdoEntry e = decode_mapping(v);
    return hex(v, 8) + " (object " + hex(e.index, 4) + ":" + hex(e.sub, 2) + ", " +
           std::to_string(e.bits) + " bits)";
  }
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
  switch (m) {
    case OperationMode::cyclic_sync_velocity:
      return "cyclic synchronous velocity";
    case OperationMode::profile_velocity:
      return "profile velocity";
    case OperationMode::cyclic_sync_position:
      return "cyclic synchronous position";
    case OperationMode::cyclic_sync_torque:
      return "cyclic synchronous torque";
  }
  return "?";
}

OperationMode mode_of(const BusConfig& c) {
  switch (c.profile) {
    case DriveProfile::joint_torque:
      return OperationMode::cyclic_sync_torque;
    case DriveProfile::joint_position:
      return OperationMode::cyclic_sync_position;
    case DriveProfile::velocity:
      break;
  }
  return c.velocity_mode;
}

bool joint(const BusConfig& c) {
  return c.profile != DriveProfile::velocity;
}

const char* pdo_name(const PdoConfig& p) {
  static const char* const names[2][2] = {{"RPDO1", "RPDO2"}, {"TPDO1", "TPDO2"}};
  const int d = p.direction == PdoDirection::rpdo ? 0 : 1;
  return p.number >= 1 && p.number <= 2 ? names[d][p.number - 1] : (d == 0 ? "RPDO" : "TPDO");
}

}  // namespace

const char* to_string(DriveProfile p) {
  switch (p) {
    case DriveProfile::velocity:
      return "velocity";
    case DriveProfile::joint_torque:
      return "joint torque";
    case DriveProfile::joint_position:
      return "joint position";
  }
  return "?";
}

ProfilePdos profile_pdos(DriveProfile profile, std::uint8_t node) {
  ProfilePdos p;
  if (profile == DriveProfile::velocity) {
    const PdoEntry r1[] = {{0x6040, 0, 16}, {0x60FF, 0, 32}};
    const PdoEntry t1[] = {{0x6041, 0, 16}, {0x606C, 0, 32}};
    const PdoEntry t2[] = {{0x6064, 0, 32}};
    p.rpdo1 = make_pdo(PdoDirection::rpdo, 1, kCobRpdo1 + node, kPdoSyncEvery, r1, 2);
    p.tpdo1 = make_pdo(PdoDirection::tpdo, 1, kCobTpdo1 + node, kPdoSyncEvery, t1, 2);
    p.tpdo2 = make_pdo(PdoDirection::tpdo, 2, kCobTpdo2 + node, kPdoSyncEvery, t2, 1);
    return p;
  }
  // joint_drive.hpp: position leads TPDO1 because the impedance law needs it every cycle.
  const PdoEntry torque[] = {{0x6040, 0, 16}, {0x6071, 0, 16}};
  const PdoEntry position[] = {{0x6040, 0, 16}, {0x607A, 0, 32}};
  const PdoEntry t1[] = {{0x6041, 0, 16}, {0x6064, 0, 32}};
  const PdoEntry t2[] = {{0x606C, 0, 32}, {0x6077, 0, 16}};
  p.rpdo1 = make_pdo(PdoDirection::rpdo, 1, kCobRpdo1 + node, kPdoSyncEvery,
                     profile == DriveProfile::joint_torque ? torque : position, 2);
  p.tpdo1 = make_pdo(PdoDirection::tpdo, 1, kCobTpdo1 + node, kPdoSyncEvery, t1, 2);
  p.tpdo2 = make_pdo(PdoDirection::tpdo, 2, kCobTpdo2 + node, kPdoSyncEvery, t2, 2);
  return p;
}

bool bus_config_error(const BusConfig& c, std::string& error) {
  const std::string name = c.config_name;
  if (c.drives < 1 || c.drives > kMaxBusDrives) {
    error = name + ".drives = " + std::to_string(c.drives) + ": expected 1..16";
    return true;
  }
  for (int i = 0; i < c.drives; ++i) {
    const std::uint8_t n = c.node_ids[static_cast<std::size_t>(i)];
    if (n < 1 || n > kMaxNodeId) {
      error = name + ".node_ids[" + std::to_string(i) + "] = " + std::to_string(n) +
              ": expected 1..127";
      return true;
    }
    for (int j = 0; j < i; ++j) {
      if (c.node_ids[static_cast<std::size_t>(j)] == n) {
        error = name + ".node_ids[" + std::to_string(i) + "] = " + std::to_string(n) +
                ": expected distinct node ids (same as node_ids[" + std::to_string(j) + "])";
        return true;
      }
    }
    if (n == c.master_node_id) {
      error = name + ".master_node_id = " + std::to_string(n) +
              ": expected an id no drive uses (node_ids[" + std::to_string(i) + "])";
      return true;
    }
    if (joint(c) && c.max_torque_per_mille[static_cast<std::size_t>(i)] == 0) {
      error = name + ".max_torque_per_mille[" + std::to_string(i) + "] = 0: expected 1..32767";
      return true;
    }
  }
  if (c.master_node_id < 1 || c.master_node_id > kMaxNodeId) {
    error = name + ".master_node_id = " + std::to_string(c.master_node_id) + ": expected 1..127";
    return true;
  }
  const int need = c.drives * 3 > 16 ? c.drives * 3 : 16;
  if (c.max_rx_frames_per_read < need) {
    error = name + ".max_rx_frames_per_read = " + std::to_string(c.max_rx_frames_per_read) +
            ": expected >= " + std::to_string(need) + " (" + std::to_string(c.drives) +
            " drives send ~" + std::to_string(3 * c.drives) + " frames per period)";
    return true;
  }
  if (c.sdo_timeout_ns <= 0 || c.boot_timeout_ns <= 0 || c.poll_ns <= 0) {
    error = name + ".sdo_timeout_ns / boot_timeout_ns / poll_ns: expected > 0";
    return true;
  }
  if (c.sync_period_ns <= 0 || c.tpdo_stale_ns <= c.sync_period_ns) {
    error = name + ".tpdo_stale_ns = " + std::to_string(c.tpdo_stale_ns) +
            ": expected more than sync_period_ns = " + std::to_string(c.sync_period_ns) + " (> 0)";
    return true;
  }
  if (c.drive_heartbeat_ms > 0 &&
      c.drive_heartbeat_timeout_ns <= static_cast<std::int64_t>(c.drive_heartbeat_ms) * kMs) {
    error = name + ".drive_heartbeat_timeout_ns = " + std::to_string(c.drive_heartbeat_timeout_ns) +
            ": expected more than drive_heartbeat_ms = " + std::to_string(c.drive_heartbeat_ms) +
            " ms";
    return true;
  }
  if (c.master_heartbeat_ms > 0 && c.drive_consumer_timeout_ms < 2 * c.master_heartbeat_ms) {
    error = name + ".drive_consumer_timeout_ms = " + std::to_string(c.drive_consumer_timeout_ms) +
            ": expected at least 2 x master_heartbeat_ms = " +
            std::to_string(2 * c.master_heartbeat_ms) +
            " (one lost heartbeat must not stop the drives)";
    return true;
  }
  return false;
}

Cia402Master::Cia402Master(hal::CanBus& bus, hal::Clock& clock, const BusConfig& config)
    : bus_(bus),
      clock_(clock),
      config_(config),
      sdo_(bus, clock, config.sdo_timeout_ns, config.poll_ns) {
  sdo_.set_retries(config.sdo_retries);
  sdo_.set_sink(this);
  if (config_.tpdo_stale_ns <= 0) config_.tpdo_stale_ns = config_.sync_period_ns * 5 / 2;
  reset_drives();
}

void Cia402Master::reset_drives() {
  for (int i = 0; i < kMaxBusDrives; ++i) {
    Drive& d = drives_[idx(i)];
    d = Drive{};
    d.node = i < config_.drives ? config_.node_ids[idx(i)] : 0;
    d.psm = PowerStateMachine(config_.fault_reset_retry_ns);
    d.pdos = profile_pdos(config_.profile, d.node);
  }
}

std::string Cia402Master::prefix(int i) const {
  char b[80];
  std::snprintf(b, sizeof b,
                "CANopen node %u (%s %d): ", static_cast<unsigned>(drives_[idx(i)].node),
                config_.role, i);
  return b;
}

int Cia402Master::drive_of(std::uint8_t node) const {
  if (node == 0) return -1;
  for (int i = 0; i < config_.drives; ++i) {
    if (drives_[idx(i)].node == node) return i;
  }
  return -1;
}

void Cia402Master::on_frame(const hal::CanFrame& f) {
  ++counters_.rx_frames;
  const CobId c = classify(f);
  const int w = drive_of(c.node);
  const std::int64_t stamp = f.stamp_ns != 0 ? f.stamp_ns : clock_.now_ns();
  const bool per_drive = c.kind == FrameKind::tpdo1 || c.kind == FrameKind::tpdo2 ||
                         c.kind == FrameKind::heartbeat || c.kind == FrameKind::emcy;
  if (!per_drive || w < 0) {
    ++counters_.unknown;  // other traffic, late SDO answers, nodes we do not own
    if (foreign_ != nullptr) foreign_->on_frame(f);  // e.g. the operator's input node
    return;
  }
  Drive& d = drives_[idx(w)];
  switch (c.kind) {
    case FrameKind::tpdo1:
    case FrameKind::tpdo2: {
      // Decoded by the mapping start() configured: a frame of another length is another's.
      const PdoConfig& p = c.kind == FrameKind::tpdo1 ? d.pdos.tpdo1 : d.pdos.tpdo2;
      std::uint32_t v[kMaxPdoEntries] = {};
      // can_id() == f.id also rules out extended, RTR and error frames (flags in f.id).
      if (!p.valid() || p.can_id() != f.id || !unpack_pdo(p, f.data, f.len, v)) break;
      for (int k = 0; k < p.count; ++k) {
        const PdoEntry& e = p.entries[idx(k)];
        switch (e.index) {
          case 0x6041:
            d.reading.statusword = static_cast<std::uint16_t>(v[k]);
            break;
          case 0x606C:
            d.reading.velocity = sign_extend(v[k], e.bits);
            break;
          case 0x6064:
            d.reading.position = sign_extend(v[k], e.bits);
            break;
          case 0x6077:
            d.reading.torque = static_cast<std::int16_t>(sign_extend(v[k], e.bits));
            break;
          default:
            break;
        }
      }
      if (c.kind == FrameKind::tpdo1) {
        ++counters_.tpdo1;
        d.reading.tpdo1_seen = true;
        d.reading.last_tpdo1_ns = stamp;
        ++d.reading.tpdo1_count;
        const bool powered =
            decode_statusword(d.reading.statusword) == hal::DriveState::operation_enabled;
        // The first TPDO1 counts as a change: what the drive did before is not known.
        if (powered != d.reading.powered || d.reading.tpdo1_count == 1) {
          d.reading.power_change_tpdo1 = d.reading.tpdo1_count;
          d.reading.power_change_ns = stamp;
        }
        d.reading.powered = powered;
      } else {
        ++counters_.tpdo2;
        d.reading.tpdo2_seen = true;
        d.reading.tpdo2_after = d.reading.tpdo1_count;
      }
      return;
    }
    case FrameKind::heartbeat: {
      Heartbeat h;
      if (decode_heartbeat(f, h) != DecodeError::ok) break;
      ++counters_.heartbeats;
      if (h.state == NmtState::boot_up) {
        d.booted = true;
        if (started_) {
          d.rebooted = true;  // its configuration (mode, reaction, PDOs) is gone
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

void Cia402Master::drain() {
  hal::CanFrame f;
  while (bus_.receive(f)) on_frame(f);
}

void Cia402Master::poll() {
  hal::CanFrame f;
  for (int n = 0; n < config_.max_rx_frames_per_read; ++n) {
    if (!bus_.receive(f)) return;
    on_frame(f);
  }
  ++counters_.rx_budget_hits;
}

bool Cia402Master::all_booted() const {
  for (int i = 0; i < config_.drives; ++i)
    if (!drives_[idx(i)].booted) return false;
  return true;
}

bool Cia402Master::all_operational() const {
  for (int i = 0; i < config_.drives; ++i)
    if (drives_[idx(i)].nmt != NmtState::operational) return false;
  return true;
}

bool Cia402Master::wait_for(std::int64_t timeout_ns, bool (Cia402Master::*done)() const) {
  const std::int64_t deadline = clock_.now_ns() + timeout_ns;
  for (;;) {
    drain();
    if ((this->*done)()) return true;
    const std::int64_t now = clock_.now_ns();
    if (now >= deadline) return false;
    clock_.sleep_until_ns(now + config_.poll_ns < deadline ? now + config_.poll_ns : deadline);
  }
}

bool Cia402Master::write_verified(int w, const char* what, std::uint16_t index, std::uint8_t sub,
                                  std::uint32_t value, std::uint8_t size, std::string& error) {
  const std::uint8_t n = drives_[idx(w)].node;
  const std::string object = "object " + hex(index, 4) + ":" + hex(sub, 2);
  const auto failed = [&](const char* step, const SdoResult& r) {
    error = prefix(w) + step + " of the " + what + " (" + object +
            ") = " + describe_value(index, sub, value) + " failed: " + r.detail();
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
    error = prefix(w) + object + " (" + what + "): wrote " + describe_value(index, sub, value) +
            ", read back " + describe_value(index, sub, back & mask);
    return false;
  }
  return true;
}

bool Cia402Master::configure_drive(int w, std::string& error) {
  const std::uint8_t n = drives_[idx(w)].node;
  const auto sdo_failure = [&](const char* what, std::uint16_t index, std::uint8_t sub,
                               const SdoResult& r) {
    error = prefix(w) + what + " (object " + hex(index, 4) + ":" + hex(sub, 2) +
            ") failed: " + r.detail();
    if (r.error == SdoError::aborted) error += " (abort code " + hex(r.abort_code, 8) + ")";
    return false;
  };
  std::uint32_t v = 0;
  SdoResult r = sdo_.upload(n, 0x1000, 0, v, 4);
  if (!r.ok()) return sdo_failure("SDO upload of the device type", 0x1000, 0, r);
  if ((v & 0xFFFF) != kProfileNumber402) {
    error = prefix(w) + "object 0x1000 device type = " + hex(v, 8) +
            ", expected a CiA 402 drive (low 16 bits 0x0192)";
    return false;
  }
  const OperationMode m = mode_of(config_);
  const auto mode = static_cast<std::uint8_t>(m);
  r = sdo_.download(n, 0x6060, 0, mode, 1);
  if (!r.ok()) return sdo_failure("SDO download of the mode of operation", 0x6060, 0, r);
  r = sdo_.upload(n, 0x6061, 0, v, 1);
  if (!r.ok()) return sdo_failure("SDO upload of the mode display", 0x6061, 0, r);
  if ((v & 0xFF) != mode) {
    error = prefix(w) + "object 0x6061 mode display = " + std::to_string(v & 0xFF) + ", expected " +
            std::to_string(mode) + " (" + mode_name(m) + ")";
    return false;
  }
  r = sdo_.download(n, 0x1017, 0, config_.drive_heartbeat_ms, 2);
  if (!r.ok()) return sdo_failure("SDO download of the producer heartbeat time", 0x1017, 0, r);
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
  if (!write_verified(w, "consumer heartbeat time", 0x1016, 1, consumer, 4, error)) return false;
  if (joint(config_)) {
    // Torques travel as per mille of the motor's rated torque: without it they mean nothing.
    r = sdo_.upload(n, 0x6076, 0, v, 4);
    if (!r.ok()) return sdo_failure("SDO upload of the motor rated torque", 0x6076, 0, r);
    if (v == 0) {
      error = prefix(w) + "object 0x6076 motor rated torque = 0 mNm, expected > 0";
      return false;
    }
    drives_[idx(w)].rated_torque_mnm = v;
    if (!write_verified(w, "max torque", 0x6072, 0, config_.max_torque_per_mille[idx(w)], 2, error))
      return false;
  }
  const ProfilePdos& p = drives_[idx(w)].pdos;
  return configure_pdo(w, p.rpdo1, error) && configure_pdo(w, p.tpdo1, error) &&
         configure_pdo(w, p.tpdo2, error);
}

// CiA 301's sequence: destroy the PDO, set its transmission type, disable the mapping, write
// the entries, enable the mapping, create the PDO. Each value is read back: a drive that keeps
// its own mapping would otherwise send frames this master decodes wrongly.
bool Cia402Master::configure_pdo(int w, const PdoConfig& p, std::string& error) {
  const char* name = pdo_name(p);
  if (const PdoMapError e = validate(p); e != PdoMapError::ok) {
    error = prefix(w) + name + ": " + to_string(e);  // a mapping this master made wrong
    return false;
  }
  const std::string cob = std::string(name) + " COB-ID";
  const std::string type = std::string(name) + " transmission type";
  const std::string count = std::string(name) + " number of mapped objects";
  const std::uint16_t ci = p.communication_index();
  const std::uint16_t mi = p.mapping_index();
  if (!write_verified(w, cob.c_str(), ci, 1, p.cob_id | kPdoCobInvalid, 4, error) ||
      !write_verified(w, type.c_str(), ci, 2, p.transmission_type, 1, error) ||
      !write_verified(w, count.c_str(), mi, 0, 0, 1, error))
    return false;
  for (int k = 0; k < p.count; ++k) {
    const std::string entry = std::string(name) + " mapping entry " + std::to_string(k + 1);
    if (!write_verified(w, entry.c_str(), mi, static_cast<std::uint8_t>(k + 1),
                        encode_mapping(p.entries[idx(k)]), 4, error))
      return false;
  }
  return write_verified(w, count.c_str(), mi, 0, p.count, 1, error) &&
         write_verified(w, cob.c_str(), ci, 1, p.cob_id, 4, error);
}

bool Cia402Master::start(std::string& error) {
  started_ = false;
  if (bus_config_error(config_, error)) return false;
  reset_drives();
  drain();  // whatever was pending belongs to before the reset
  const NmtCommand reset =
      config_.reset_node ? NmtCommand::reset_node : NmtCommand::reset_communication;
  if (bus_.send(encode_nmt(reset, 0)) != hal::SendResult::sent) {
    error = std::string("CANopen start-up: NMT ") + to_string(reset) +
            " could not be sent (bus state " + hal::to_string(bus_.state()) + ")";
    return false;
  }
  if (!wait_for(config_.boot_timeout_ns, &Cia402Master::all_booted)) {
    for (int w = 0; w < config_.drives; ++w) {
      const Drive& d = drives_[idx(w)];
      if (d.booted) continue;
      error = prefix(w) + "no boot-up message (COB-ID " + hex(kCobHeartbeat + d.node, 3) +
              ") within " + std::to_string(config_.boot_timeout_ns / kMs) + " ms after NMT " +
              to_string(reset);
      return false;
    }
  }
  for (int w = 0; w < config_.drives; ++w) {
    if (!configure_drive(w, error)) return false;
  }
  if (bus_.send(encode_nmt(NmtCommand::start, 0)) != hal::SendResult::sent) {
    error = std::string("CANopen start-up: NMT start could not be sent (bus state ") +
            hal::to_string(bus_.state()) + ")";
    return false;
  }
  if (config_.drive_heartbeat_ms > 0 &&
      !wait_for(config_.boot_timeout_ns, &Cia402Master::all_operational)) {
    for (int w = 0; w < config_.drives; ++w) {
      const Drive& d = drives_[idx(w)];
      if (d.nmt == NmtState::operational) continue;
      error = prefix(w) + "heartbeat reports NMT state " +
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
  last_cycle_ns_ = 0;
  return true;
}

bool Cia402Master::bus_ok() const {
  const hal::BusState bs = bus_.state();
  return started_ && bs != hal::BusState::bus_off && bs != hal::BusState::down;
}

hal::Status Cia402Master::status(int i, std::int64_t now, hal::DriveStatus& s) const {
  const Drive& d = drives_[idx(i)];
  s.statusword = d.reading.statusword;
  s.state =
      d.reading.tpdo1_seen ? decode_statusword(d.reading.statusword) : hal::DriveState::unknown;
  const bool hb_fresh =
      config_.drive_heartbeat_ms == 0 ||
      (d.heartbeat_seen && now - d.last_heartbeat_ns <= config_.drive_heartbeat_timeout_ns);
  s.heartbeat_ok = started_ && hb_fresh && !d.rebooted && d.nmt == NmtState::operational;
  s.emcy_pending = d.emcy_pending;
  s.emcy_code = d.emcy_code;
  s.error_register = d.error_register;
  s.last_tpdo_ns = d.reading.last_tpdo1_ns;
  if (!s.heartbeat_ok) return hal::Status::failed;
  if (!d.reading.tpdo1_seen || now - d.reading.last_tpdo1_ns > config_.tpdo_stale_ns)
    return hal::Status::stale;
  return hal::Status::ok;
}

std::uint16_t Cia402Master::controlword(int i, hal::DriveRequest request, std::int64_t now) {
  Drive& d = drives_[idx(i)];
  return d.psm.step(request, d.reading.tpdo1_seen ? d.reading.statusword : 0, now);
}

bool Cia402Master::enabled(int i, hal::DriveRequest request) const {
  const Drive& d = drives_[idx(i)];
  return d.reading.tpdo1_seen &&
         decode_statusword(d.reading.statusword) == hal::DriveState::operation_enabled &&
         request == hal::DriveRequest::enable;
}

bool Cia402Master::send_target(int i, std::uint16_t cw, std::int32_t target) {
  const PdoConfig& m = drives_[idx(i)].pdos.rpdo1;
  std::uint32_t values[kMaxPdoEntries] = {};
  for (int k = 0; k < m.count; ++k) {
    switch (m.entries[idx(k)].index) {
      case 0x6040:
        values[k] = cw;
        break;
      case 0x60FF:
      case 0x607A:
      case 0x6071:  // pack_pdo keeps the entry's 16 bits: the i16 two's complement
        values[k] = static_cast<std::uint32_t>(target);
        break;
      default:
        break;
    }
  }
  std::uint8_t data[8] = {};
  const std::uint8_t len = pack_pdo(m, values, data);
  if (bus_.send(encode_pdo(m.can_id(), data, len)) == hal::SendResult::sent) return true;
  ++counters_.tx_failed;
  return false;
}

bool Cia402Master::end_cycle(std::int64_t now) {
  // SYNC goes out once per cycle: a gap of two periods means the drives saw a late SYNC.
  if (last_cycle_ns_ != 0 && now - last_cycle_ns_ > 2 * config_.sync_period_ns)
    ++counters_.late_writes;
  last_cycle_ns_ = now;
  bool ok = true;
  const auto send = [&](const hal::CanFrame& f) {
    if (bus_.send(f) != hal::SendResult::sent) {
      ok = false;
      ++counters_.tx_failed;
    }
  };
  send(encode_sync());
  ++counters_.syncs;
  if (config_.master_heartbeat_ms > 0 && now >= next_master_hb_ns_) {
    send(encode_heartbeat(config_.master_node_id, NmtState::operational));
    const std::int64_t period = static_cast<std::int64_t>(config_.master_heartbeat_ms) * kMs;
    next_master_hb_ns_ += period;
    if (next_master_hb_ns_ <= now) next_master_hb_ns_ = now + period;
  }
  return ok;
}

}  // namespace tandem::canopen
