#include "hal/canopen/cia301.hpp"

#include <cmath>
#include <limits>

namespace tandem::canopen {
namespace {

constexpr std::uint32_t kFlagMask = CanFrame::kEffFlag | CanFrame::kRtrFlag | CanFrame::kErrFlag;

bool plain_data_frame(const CanFrame& f) {
  return (f.id & kFlagMask) == 0 && f.len <= 8;
}

CanFrame make_frame(std::uint32_t id, std::uint8_t len) {
  CanFrame f;
  f.id = id;
  f.len = len;
  return f;
}

// Node id from a COB-ID in [base+1, base+127], 0 when outside.
std::uint8_t node_in(std::uint32_t id, std::uint32_t base) {
  if (id <= base || id > base + kMaxNodeId) return 0;
  return static_cast<std::uint8_t>(id - base);
}

bool valid_nmt_state(std::uint8_t s) {
  return s == 0x00 || s == 0x04 || s == 0x05 || s == 0x7F;
}

// Expedited size from the "n" field (bits 3..2 = number of bytes that do NOT hold data).
std::uint8_t expedited_size(std::uint8_t cmd) {
  if ((cmd & 0x01) == 0) return 0;  // size not indicated
  return static_cast<std::uint8_t>(4 - ((cmd >> 2) & 0x03));
}

std::uint32_t masked_value(const std::uint8_t* d, std::uint8_t size) {
  const std::uint32_t v = get_u32(d);
  if (size == 0 || size >= 4) return v;
  return v & ((1U << (8U * size)) - 1U);
}

CanFrame sdo_frame(std::uint32_t cob, std::uint8_t cmd, std::uint16_t index, std::uint8_t sub,
                   std::uint32_t value) {
  CanFrame f = make_frame(cob, 8);
  f.data[0] = cmd;
  put_u16(&f.data[1], index);
  f.data[3] = sub;
  put_u32(&f.data[4], value);
  return f;
}

std::uint8_t clamp_size(std::uint8_t size) {
  if (size < 1) return 1;
  return size > 4 ? 4 : size;
}

std::uint32_t truncate(std::uint32_t value, std::uint8_t size) {
  return size >= 4 ? value : value & ((1U << (8U * size)) - 1U);
}

}  // namespace

const char* to_string(DecodeError e) {
  switch (e) {
    case DecodeError::ok:
      return "ok";
    case DecodeError::wrong_length:
      return "wrong length";
    case DecodeError::wrong_cob_id:
      return "wrong COB-ID";
    case DecodeError::bad_frame_type:
      return "not a standard data frame";
    case DecodeError::bad_node_id:
      return "bad node id";
    case DecodeError::bad_command:
      return "bad command";
    case DecodeError::bad_value:
      return "bad value";
    case DecodeError::unsupported:
      return "unsupported";
  }
  return "unknown";
}

CobId classify(const CanFrame& f) {
  CobId c;
  if ((f.id & kFlagMask) != 0) return c;
  const std::uint32_t id = f.id;
  if (id == kCobNmt) return {FrameKind::nmt, 0};
  if (id == kCobSync) return {FrameKind::sync, 0};
  struct Range {
    std::uint32_t base;
    FrameKind kind;
  };
  static constexpr Range kRanges[] = {
      {kCobEmcy, FrameKind::emcy},         {kCobTpdo1, FrameKind::tpdo1},
      {kCobRpdo1, FrameKind::rpdo1},       {kCobTpdo2, FrameKind::tpdo2},
      {kCobRpdo2, FrameKind::rpdo2},       {kCobSdoTx, FrameKind::sdo_response},
      {kCobSdoRx, FrameKind::sdo_request}, {kCobHeartbeat, FrameKind::heartbeat},
  };
  for (const Range& r : kRanges) {
    const std::uint8_t node = node_in(id, r.base);
    if (node != 0) return {r.kind, node};
  }
  return c;
}

// ----------------------------------------------------------------------------------- NMT
const char* to_string(NmtCommand c) {
  switch (c) {
    case NmtCommand::start:
      return "start";
    case NmtCommand::stop:
      return "stop";
    case NmtCommand::enter_pre_operational:
      return "enter pre-operational";
    case NmtCommand::reset_node:
      return "reset node";
    case NmtCommand::reset_communication:
      return "reset communication";
  }
  return "unknown";
}

CanFrame encode_nmt(NmtCommand command, std::uint8_t node) {
  CanFrame f = make_frame(kCobNmt, 2);
  f.data[0] = static_cast<std::uint8_t>(command);
  f.data[1] = node;
  return f;
}

DecodeError decode_nmt(const CanFrame& f, NmtMessage& out) {
  if (!plain_data_frame(f)) return DecodeError::bad_frame_type;
  if (f.id != kCobNmt) return DecodeError::wrong_cob_id;
  if (f.len != 2) return DecodeError::wrong_length;
  const std::uint8_t cmd = f.data[0];
  if (cmd != 0x01 && cmd != 0x02 && cmd != 0x80 && cmd != 0x81 && cmd != 0x82)
    return DecodeError::bad_command;
  if (f.data[1] > kMaxNodeId) return DecodeError::bad_node_id;
  out.command = static_cast<NmtCommand>(cmd);
  out.node = f.data[1];
  return DecodeError::ok;
}

// ---------------------------------------------------------------------------------- SYNC
CanFrame encode_sync() {
  return make_frame(kCobSync, 0);
}

DecodeError decode_sync(const CanFrame& f) {
  if (!plain_data_frame(f)) return DecodeError::bad_frame_type;
  if (f.id != kCobSync) return DecodeError::wrong_cob_id;
  if (f.len > 1) return DecodeError::wrong_length;
  return DecodeError::ok;
}

// ----------------------------------------------------------------------------- heartbeat
const char* to_string(NmtState s) {
  switch (s) {
    case NmtState::boot_up:
      return "boot-up";
    case NmtState::stopped:
      return "stopped";
    case NmtState::operational:
      return "operational";
    case NmtState::pre_operational:
      return "pre-operational";
  }
  return "unknown";
}

const char* to_string(CommErrorBehaviour b) {
  switch (b) {
    case CommErrorBehaviour::pre_operational:
      return "pre-operational";
    case CommErrorBehaviour::no_change:
      return "no state change";
    case CommErrorBehaviour::stopped:
      return "stopped";
  }
  return static_cast<std::uint8_t>(b) >= 0x80 ? "manufacturer-specific" : "reserved";
}

CanFrame encode_heartbeat(std::uint8_t node, NmtState state) {
  CanFrame f = make_frame(kCobHeartbeat + node, 1);
  f.data[0] = static_cast<std::uint8_t>(state);
  return f;
}

DecodeError decode_heartbeat(const CanFrame& f, Heartbeat& out) {
  if (!plain_data_frame(f)) return DecodeError::bad_frame_type;
  const std::uint8_t node = node_in(f.id, kCobHeartbeat);
  if (node == 0) return DecodeError::wrong_cob_id;
  if (f.len != 1) return DecodeError::wrong_length;
  // Bit 7 is the node-guarding toggle bit; it is always 0 in a heartbeat.
  if (!valid_nmt_state(f.data[0])) return DecodeError::bad_value;
  out.node = node;
  out.state = static_cast<NmtState>(f.data[0]);
  return DecodeError::ok;
}

// ---------------------------------------------------------------------------------- EMCY
CanFrame encode_emcy(const Emcy& e) {
  CanFrame f = make_frame(kCobEmcy + e.node, 8);
  put_u16(&f.data[0], e.error_code);
  f.data[2] = e.error_register;
  for (int i = 0; i < 5; ++i) f.data[3 + i] = e.vendor[i];
  return f;
}

DecodeError decode_emcy(const CanFrame& f, Emcy& out) {
  if (!plain_data_frame(f)) return DecodeError::bad_frame_type;
  const std::uint8_t node = node_in(f.id, kCobEmcy);
  if (node == 0) return DecodeError::wrong_cob_id;
  if (f.len != 8) return DecodeError::wrong_length;
  out.node = node;
  out.error_code = get_u16(&f.data[0]);
  out.error_register = f.data[2];
  for (int i = 0; i < 5; ++i) out.vendor[i] = f.data[3 + i];
  return DecodeError::ok;
}

const char* emcy_code_class(std::uint16_t code) {
  if (code == 0x0000) return "error reset / no error";
  const unsigned hi = code >> 8U;
  switch (hi >> 4U) {
    case 0x1:
      return "generic error";
    case 0x2:
      return "current";
    case 0x3:
      return "voltage";
    case 0x4:
      return "temperature";
    case 0x5:
      return "device hardware";
    case 0x6:
      return "device software";
    case 0x7:
      return "additional modules";
    case 0x8:
      if (hi == 0x81) return "communication";
      if (hi == 0x82) return "protocol error";
      return "monitoring";
    case 0x9:
      return "external error";
    case 0xF:
      if (hi == 0xFF) return "device specific";
      return "additional functions";
    default:
      return "reserved";
  }
}

// ----------------------------------------------------------------------------------- SDO
CanFrame encode_sdo_upload_request(std::uint8_t node, std::uint16_t index, std::uint8_t sub) {
  return sdo_frame(kCobSdoRx + node, 0x40, index, sub, 0);
}

CanFrame encode_sdo_download_request(std::uint8_t node, std::uint16_t index, std::uint8_t sub,
                                     std::uint32_t value, std::uint8_t size) {
  const std::uint8_t n = clamp_size(size);
  const auto cmd = static_cast<std::uint8_t>(0x23 | ((4 - n) << 2));
  return sdo_frame(kCobSdoRx + node, cmd, index, sub, truncate(value, n));
}

CanFrame encode_sdo_upload_response(std::uint8_t node, std::uint16_t index, std::uint8_t sub,
                                    std::uint32_t value, std::uint8_t size) {
  const std::uint8_t n = clamp_size(size);
  const auto cmd = static_cast<std::uint8_t>(0x43 | ((4 - n) << 2));
  return sdo_frame(kCobSdoTx + node, cmd, index, sub, truncate(value, n));
}

CanFrame encode_sdo_download_response(std::uint8_t node, std::uint16_t index, std::uint8_t sub) {
  return sdo_frame(kCobSdoTx + node, 0x60, index, sub, 0);
}

CanFrame encode_sdo_abort(std::uint8_t node, std::uint16_t index, std::uint8_t sub,
                          std::uint32_t abort_code, bool from_server) {
  return sdo_frame((from_server ? kCobSdoTx : kCobSdoRx) + node, 0x80, index, sub, abort_code);
}

DecodeError decode_sdo_request(const CanFrame& f, SdoRequest& out) {
  if (!plain_data_frame(f)) return DecodeError::bad_frame_type;
  const std::uint8_t node = node_in(f.id, kCobSdoRx);
  if (node == 0) return DecodeError::wrong_cob_id;
  if (f.len != 8) return DecodeError::wrong_length;
  const std::uint8_t cmd = f.data[0];
  SdoRequest r;
  r.node = node;
  r.index = get_u16(&f.data[1]);
  r.subindex = f.data[3];
  switch (cmd >> 5) {
    case 1:                                                    // initiate download
      if ((cmd & 0x02) == 0) return DecodeError::unsupported;  // segmented
      r.kind = SdoKind::download;
      r.size = expedited_size(cmd);
      r.value = masked_value(&f.data[4], r.size);
      break;
    case 2:  // initiate upload
      r.kind = SdoKind::upload;
      break;
    case 4:  // abort
      r.kind = SdoKind::abort;
      r.abort_code = get_u32(&f.data[4]);
      break;
    case 0:  // download segment
    case 3:  // upload segment
    case 5:  // block upload
    case 6:  // block download
      return DecodeError::unsupported;
    default:
      return DecodeError::bad_command;
  }
  out = r;
  return DecodeError::ok;
}

DecodeError decode_sdo_response(const CanFrame& f, SdoResponse& out) {
  if (!plain_data_frame(f)) return DecodeError::bad_frame_type;
  const std::uint8_t node = node_in(f.id, kCobSdoTx);
  if (node == 0) return DecodeError::wrong_cob_id;
  if (f.len != 8) return DecodeError::wrong_length;
  const std::uint8_t cmd = f.data[0];
  SdoResponse r;
  r.node = node;
  r.index = get_u16(&f.data[1]);
  r.subindex = f.data[3];
  switch (cmd >> 5) {
    case 2:                                                    // initiate upload response
      if ((cmd & 0x02) == 0) return DecodeError::unsupported;  // segmented
      r.kind = SdoKind::upload;
      r.size = expedited_size(cmd);
      r.value = masked_value(&f.data[4], r.size);
      break;
    case 3:  // initiate download response
      r.kind = SdoKind::download;
      break;
    case 4:
      r.kind = SdoKind::abort;
      r.abort_code = get_u32(&f.data[4]);
      break;
    case 0:
    case 1:
    case 5:
    case 6:
      return DecodeError::unsupported;
    default:
      return DecodeError::bad_command;
  }
  out = r;
  return DecodeError::ok;
}

const char* sdo_abort_to_string(std::uint32_t code) {
  using namespace sdo_abort;
  switch (code) {
    case kToggleBit:
      return "toggle bit not alternated";
    case kTimeout:
      return "SDO protocol timed out";
    case kUnknownCommand:
      return "client/server command specifier not valid or unknown";
    case kInvalidBlockSize:
      return "invalid block size";
    case kInvalidSequence:
      return "invalid sequence number";
    case kCrcError:
      return "CRC error";
    case kOutOfMemory:
      return "out of memory";
    case kUnsupportedAccess:
      return "unsupported access to an object";
    case kWriteOnly:
      return "attempt to read a write only object";
    case kReadOnly:
      return "attempt to write a read only object";
    case kNoObject:
      return "object does not exist in the object dictionary";
    case kCannotMap:
      return "object cannot be mapped to the PDO";
    case kPdoLength:
      return "number and length of mapped objects would exceed PDO length";
    case kParameterIncompatible:
      return "general parameter incompatibility";
    case kInternalIncompatible:
      return "general internal incompatibility in the device";
    case kHardwareError:
      return "access failed due to a hardware error";
    case kLengthMismatch:
      return "data type does not match, length of service parameter does not match";
    case kLengthTooHigh:
      return "data type does not match, length of service parameter too high";
    case kLengthTooLow:
      return "data type does not match, length of service parameter too low";
    case kNoSubindex:
      return "sub-index does not exist";
    case kInvalidValue:
      return "invalid value for parameter (download only)";
    case kValueTooHigh:
      return "value of parameter written too high (download only)";
    case kValueTooLow:
      return "value of parameter written too low (download only)";
    case kMaxBelowMin:
      return "maximum value is less than minimum value";
    case kResourceUnavailable:
      return "resource not available: SDO connection";
    case kGeneral:
      return "general error";
    case kCannotStore:
      return "data cannot be transferred or stored to the application";
    case kLocalControl:
      return "data cannot be transferred or stored because of local control";
    case kDeviceState:
      return "data cannot be transferred or stored because of the present device state";
    case kNoDictionary:
      return "object dictionary dynamic generation fails or no object dictionary";
    case kNoData:
      return "no data available";
    default:
      return "unknown abort code";
  }
}

// ----------------------------------------------------------------------------------- PDO
std::int32_t to_drive_units(double value, double unit) {
  const double u = std::round(value / unit);
  constexpr auto kMax = std::numeric_limits<std::int32_t>::max();
  constexpr auto kMin = std::numeric_limits<std::int32_t>::min();
  if (std::isnan(u)) return 0;
  if (u >= static_cast<double>(kMax)) return kMax;
  if (u <= static_cast<double>(kMin)) return kMin;
  return static_cast<std::int32_t>(u);
}

CanFrame encode_pdo(std::uint32_t cob_id, const std::uint8_t* data, std::uint8_t len) {
  const std::uint8_t n = len > 8 ? 8 : len;
  CanFrame f = make_frame(cob_id, n);
  for (std::uint8_t i = 0; i < n; ++i) f.data[i] = data[i];
  return f;
}

CanFrame encode_rpdo1(std::uint8_t node, const VelocityRpdo& p) {
  CanFrame f = make_frame(kCobRpdo1 + node, 6);
  put_u16(&f.data[0], p.controlword);
  put_u32(&f.data[2], static_cast<std::uint32_t>(p.target_velocity));
  return f;
}

CanFrame encode_tpdo1(std::uint8_t node, const VelocityTpdo1& p) {
  CanFrame f = make_frame(kCobTpdo1 + node, 6);
  put_u16(&f.data[0], p.statusword);
  put_u32(&f.data[2], static_cast<std::uint32_t>(p.velocity_actual));
  return f;
}

CanFrame encode_tpdo2(std::uint8_t node, const VelocityTpdo2& p) {
  CanFrame f = make_frame(kCobTpdo2 + node, 4);
  put_u32(&f.data[0], static_cast<std::uint32_t>(p.position_actual));
  return f;
}

DecodeError check_pdo(const CanFrame& f, std::uint32_t base, std::uint8_t len, std::uint8_t& node) {
  if (!plain_data_frame(f)) return DecodeError::bad_frame_type;
  node = node_in(f.id, base);
  if (node == 0) return DecodeError::wrong_cob_id;
  // CiA 301: a PDO shorter than its mapping is an error; longer ones are accepted (the extra
  // bytes are unmapped), but our drives never send longer ones, so we insist on exact.
  if (f.len != len) return DecodeError::wrong_length;
  return DecodeError::ok;
}

DecodeError decode_rpdo1(const CanFrame& f, std::uint8_t& node, VelocityRpdo& out) {
  const DecodeError e = check_pdo(f, kCobRpdo1, 6, node);
  if (e != DecodeError::ok) return e;
  out.controlword = get_u16(&f.data[0]);
  out.target_velocity = static_cast<std::int32_t>(get_u32(&f.data[2]));
  return DecodeError::ok;
}

DecodeError decode_tpdo1(const CanFrame& f, std::uint8_t& node, VelocityTpdo1& out) {
  const DecodeError e = check_pdo(f, kCobTpdo1, 6, node);
  if (e != DecodeError::ok) return e;
  out.statusword = get_u16(&f.data[0]);
  out.velocity_actual = static_cast<std::int32_t>(get_u32(&f.data[2]));
  return DecodeError::ok;
}

DecodeError decode_tpdo2(const CanFrame& f, std::uint8_t& node, VelocityTpdo2& out) {
  const DecodeError e = check_pdo(f, kCobTpdo2, 4, node);
  if (e != DecodeError::ok) return e;
  out.position_actual = static_cast<std::int32_t>(get_u32(&f.data[0]));
  return DecodeError::ok;
}

}  // namespace tandem::canopen
