#pragma once
// CiA 301 frame encoding/decoding: the subset a velocity base needs (NMT, SYNC, EMCY, expedited
// SDO, heartbeat/boot-up, PDO payloads). Plain functions without state so that they can be
// fuzzed and used by the master, the drive emulator and tools alike. Decoders never trust the
// frame: every length, COB-ID and command byte is checked and reported as a DecodeError.
#include <cstdint>

#include "hal/can_bus.hpp"

namespace tandem::canopen {

using hal::CanFrame;

// Pre-defined connection set (CiA 301 7.3.5), function code part of the 11-bit COB-ID.
inline constexpr std::uint32_t kCobNmt = 0x000;
inline constexpr std::uint32_t kCobSync = 0x080;
inline constexpr std::uint32_t kCobEmcy = 0x080;       // + node id (1..127)
inline constexpr std::uint32_t kCobTpdo1 = 0x180;      // + node id
inline constexpr std::uint32_t kCobRpdo1 = 0x200;      // + node id
inline constexpr std::uint32_t kCobTpdo2 = 0x280;      // + node id
inline constexpr std::uint32_t kCobRpdo2 = 0x300;      // + node id
inline constexpr std::uint32_t kCobSdoTx = 0x580;      // server -> client (response), + node id
inline constexpr std::uint32_t kCobSdoRx = 0x600;      // client -> server (request), + node id
inline constexpr std::uint32_t kCobHeartbeat = 0x700;  // + node id
inline constexpr std::uint8_t kMaxNodeId = 127;

enum class DecodeError : std::uint8_t {
  ok,
  wrong_length,    // DLC does not match what the protocol requires
  wrong_cob_id,    // the COB-ID is not the one this decoder handles
  bad_frame_type,  // extended id, RTR or error frame where a plain data frame was expected
  bad_node_id,     // node id 0 or > 127 where a node id is required
  bad_command,     // unknown NMT command / SDO command specifier
  bad_value,       // a field holds a value the protocol does not define
  unsupported,     // valid CANopen but outside our subset (segmented / block SDO)
};
const char* to_string(DecodeError e);

// ---------------------------------------------------------------------------------- COB-ID
enum class FrameKind : std::uint8_t {
  nmt,
  sync,
  emcy,
  tpdo1,
  tpdo2,
  rpdo1,
  rpdo2,
  sdo_response,
  sdo_request,
  heartbeat,
  unknown
};
struct CobId {
  FrameKind kind = FrameKind::unknown;
  std::uint8_t node = 0;  // 0 for broadcast objects (NMT, SYNC)
};
// Classifies by COB-ID only (no length check). Extended, RTR and error frames are `unknown`.
CobId classify(const CanFrame& f);

// --------------------------------------------------------------------------------------- NMT
enum class NmtCommand : std::uint8_t {
  start = 0x01,
  stop = 0x02,
  enter_pre_operational = 0x80,
  reset_node = 0x81,
  reset_communication = 0x82,
};
const char* to_string(NmtCommand c);

struct NmtMessage {
  NmtCommand command = NmtCommand::start;
  std::uint8_t node = 0;  // 0 = all nodes
};
CanFrame encode_nmt(NmtCommand command, std::uint8_t node);
DecodeError decode_nmt(const CanFrame& f, NmtMessage& out);

// -------------------------------------------------------------------------------------- SYNC
// Without counter (DLC 0); a counter byte (DLC 1) is accepted by the decoder.
CanFrame encode_sync();
DecodeError decode_sync(const CanFrame& f);

// ----------------------------------------------------------------------- heartbeat / boot-up
enum class NmtState : std::uint8_t {
  boot_up = 0x00,  // also "initialising"; a heartbeat with this state is the boot-up message
  stopped = 0x04,
  operational = 0x05,
  pre_operational = 0x7F,
};
const char* to_string(NmtState s);

struct Heartbeat {
  std::uint8_t node = 0;
  NmtState state = NmtState::boot_up;
};
CanFrame encode_heartbeat(std::uint8_t node, NmtState state);
DecodeError decode_heartbeat(const CanFrame& f, Heartbeat& out);

// Error behaviour 0x1029:01 (u8), "communication error" (e.g. a heartbeat consumer timeout): the
// NMT state the node goes to. 0 changes only from operational; 3..0x7F reserved, 0x80..0xFF
// manufacturer-specific. CiA 301 default: 0.
enum class CommErrorBehaviour : std::uint8_t {
  pre_operational = 0,
  no_change = 1,
  stopped = 2,
};
inline constexpr CommErrorBehaviour kCommErrorDefault = CommErrorBehaviour::pre_operational;
// "pre-operational", "no state change", "stopped"; "reserved" / "manufacturer-specific" else.
const char* to_string(CommErrorBehaviour b);

// -------------------------------------------------------------------------------------- EMCY
struct Emcy {
  std::uint8_t node = 0;
  std::uint16_t error_code = 0;     // 0x0000 = error reset / no error
  std::uint8_t error_register = 0;  // object 0x1001
  std::uint8_t vendor[5] = {};
};
CanFrame encode_emcy(const Emcy& e);
DecodeError decode_emcy(const CanFrame& f, Emcy& out);
// Error-code class per CiA 301 table 21 (upper byte), e.g. "current", "temperature".
const char* emcy_code_class(std::uint16_t error_code);

// Error codes the emulator and the master use.
inline constexpr std::uint16_t kEmcyNoError = 0x0000;
inline constexpr std::uint16_t kEmcyGeneric = 0x1000;
inline constexpr std::uint16_t kEmcyOverCurrent = 0x2310;
inline constexpr std::uint16_t kEmcyOverVoltage = 0x3210;
inline constexpr std::uint16_t kEmcyOverTemperature = 0x4210;
inline constexpr std::uint16_t kEmcyCommunication = 0x8100;  // communication, generic
inline constexpr std::uint16_t kEmcyHeartbeat = 0x8130;  // life guard / heartbeat error
// Error register bits (0x1001).
inline constexpr std::uint8_t kErrRegGeneric = 0x01;
inline constexpr std::uint8_t kErrRegCurrent = 0x02;
inline constexpr std::uint8_t kErrRegVoltage = 0x04;
inline constexpr std::uint8_t kErrRegTemperature = 0x08;
inline constexpr std::uint8_t kErrRegCommunication = 0x10;

// --------------------------------------------------------------------------- expedited SDO
enum class SdoKind : std::uint8_t { upload, download, abort };

// Client -> server. For download, `size` is 1, 2, 4 (3 is legal CANopen and accepted too) or 0
// when the client did not indicate the size (command 0x22).
struct SdoRequest {
  SdoKind kind = SdoKind::upload;
  std::uint8_t node = 0;
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint8_t size = 0;
  std::uint32_t value = 0;       // download data (little-endian bytes, zero-extended)
  std::uint32_t abort_code = 0;  // kind == abort
};

// Server -> client. upload: value/size; download: acknowledgement; abort: abort_code.
struct SdoResponse {
  SdoKind kind = SdoKind::upload;
  std::uint8_t node = 0;
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint8_t size = 0;  // upload: 1..4, or 0 if the server did not indicate the size
  std::uint32_t value = 0;
  std::uint32_t abort_code = 0;
};

CanFrame encode_sdo_upload_request(std::uint8_t node, std::uint16_t index, std::uint8_t sub);
// size must be 1..4; larger sizes are clamped to 4 (expedited transfers carry at most 4 bytes).
CanFrame encode_sdo_download_request(std::uint8_t node, std::uint16_t index, std::uint8_t sub,
                                     std::uint32_t value, std::uint8_t size);
CanFrame encode_sdo_upload_response(std::uint8_t node, std::uint16_t index, std::uint8_t sub,
                                    std::uint32_t value, std::uint8_t size);
CanFrame encode_sdo_download_response(std::uint8_t node, std::uint16_t index, std::uint8_t sub);
// from_server selects the COB-ID (0x580+node) versus the client side (0x600+node).
CanFrame encode_sdo_abort(std::uint8_t node, std::uint16_t index, std::uint8_t sub,
                          std::uint32_t abort_code, bool from_server);
DecodeError decode_sdo_request(const CanFrame& f, SdoRequest& out);
DecodeError decode_sdo_response(const CanFrame& f, SdoResponse& out);

// CiA 301 table 22 abort codes.
namespace sdo_abort {
inline constexpr std::uint32_t kToggleBit = 0x05030000;
inline constexpr std::uint32_t kTimeout = 0x05040000;
inline constexpr std::uint32_t kUnknownCommand = 0x05040001;
inline constexpr std::uint32_t kInvalidBlockSize = 0x05040002;
inline constexpr std::uint32_t kInvalidSequence = 0x05040003;
inline constexpr std::uint32_t kCrcError = 0x05040004;
inline constexpr std::uint32_t kOutOfMemory = 0x05040005;
inline constexpr std::uint32_t kUnsupportedAccess = 0x06010000;
inline constexpr std::uint32_t kWriteOnly = 0x06010001;
inline constexpr std::uint32_t kReadOnly = 0x06010002;
inline constexpr std::uint32_t kNoObject = 0x06020000;
inline constexpr std::uint32_t kCannotMap = 0x06040041;
inline constexpr std::uint32_t kPdoLength = 0x06040042;
inline constexpr std::uint32_t kParameterIncompatible = 0x06040043;
inline constexpr std::uint32_t kInternalIncompatible = 0x06040047;
inline constexpr std::uint32_t kHardwareError = 0x06060000;
inline constexpr std::uint32_t kLengthMismatch = 0x06070010;
inline constexpr std::uint32_t kLengthTooHigh = 0x06070012;
inline constexpr std::uint32_t kLengthTooLow = 0x06070013;
inline constexpr std::uint32_t kNoSubindex = 0x06090011;
inline constexpr std::uint32_t kInvalidValue = 0x06090030;
inline constexpr std::uint32_t kValueTooHigh = 0x06090031;
inline constexpr std::uint32_t kValueTooLow = 0x06090032;
inline constexpr std::uint32_t kMaxBelowMin = 0x06090036;
inline constexpr std::uint32_t kResourceUnavailable = 0x060A0023;
inline constexpr std::uint32_t kGeneral = 0x08000000;
inline constexpr std::uint32_t kCannotStore = 0x08000020;
inline constexpr std::uint32_t kLocalControl = 0x08000021;
inline constexpr std::uint32_t kDeviceState = 0x08000022;
inline constexpr std::uint32_t kNoDictionary = 0x08000023;
inline constexpr std::uint32_t kNoData = 0x08000024;
}  // namespace sdo_abort
// Readable text for an abort code; "unknown abort code" for codes outside the table.
const char* sdo_abort_to_string(std::uint32_t abort_code);

// --------------------------------------------------------------------------------------- PDO
// Generic PDO frame (COB-ID + up to 8 payload bytes; longer payloads are truncated to 8).
CanFrame encode_pdo(std::uint32_t cob_id, const std::uint8_t* data, std::uint8_t len);

// The wheel drives' mapping (configured by SDO at start-up, cia402_master.hpp; also the drive
// emulator's default, and what the emergency quick stop sends):
//   RPDO1 0x200+node, 6 bytes: controlword 0x6040 (u16) | target velocity 0x60FF (i32)
//   TPDO1 0x180+node, 6 bytes: statusword 0x6041 (u16)  | velocity actual 0x606C (i32)
//   TPDO2 0x280+node, 4 bytes: position actual 0x6064 (i32)
// Three objects of 10 bytes do not fit one classic CAN frame, hence the second TPDO.
struct VelocityRpdo {
  std::uint16_t controlword = 0;
  std::int32_t target_velocity = 0;
};
struct VelocityTpdo1 {
  std::uint16_t statusword = 0;
  std::int32_t velocity_actual = 0;
};
struct VelocityTpdo2 {
  std::int32_t position_actual = 0;
};
CanFrame encode_rpdo1(std::uint8_t node, const VelocityRpdo& p);
CanFrame encode_tpdo1(std::uint8_t node, const VelocityTpdo1& p);
CanFrame encode_tpdo2(std::uint8_t node, const VelocityTpdo2& p);
// `node` receives the node id from the COB-ID.
DecodeError decode_rpdo1(const CanFrame& f, std::uint8_t& node, VelocityRpdo& out);
DecodeError decode_tpdo1(const CanFrame& f, std::uint8_t& node, VelocityTpdo1& out);
DecodeError decode_tpdo2(const CanFrame& f, std::uint8_t& node, VelocityTpdo2& out);

// The checks every fixed-mapping PDO decoder makes: a plain data frame, a COB-ID of
// base + node (node 1..127, returned in `node`) and exactly `len` payload bytes.
DecodeError check_pdo(const CanFrame& f, std::uint32_t base, std::uint8_t len, std::uint8_t& node);

// value / unit rounded to the nearest drive unit, saturated to the i32 range; NaN gives 0.
std::int32_t to_drive_units(double value, double unit);

// Little-endian field helpers (CANopen is little-endian on the wire).
constexpr std::uint16_t get_u16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
constexpr std::uint32_t get_u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}
constexpr void put_u16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v & 0xFF);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
constexpr void put_u32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFF);
}

}  // namespace tandem::canopen
