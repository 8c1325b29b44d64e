#pragma once
// CiA 402 (drives and motion control) power state machine: statusword decoding, controlword
// commands, the drive-side transition function (used by the drive emulator) and the master-side
// helper that walks a drive to the requested state one controlword per cycle.
#include <cstdint>

#include "hal/wheel_base.hpp"

namespace tandem::canopen {

using hal::DriveState;

// Modes of operation (0x6060 / 0x6061): the wheels' velocity modes, the joints' cyclic
// synchronous position and torque modes.
enum class OperationMode : std::int8_t {
  profile_velocity = 3,
  cyclic_sync_position = 8,
  cyclic_sync_velocity = 9,
  cyclic_sync_torque = 10,
};
inline constexpr std::uint16_t kProfileNumber402 = 0x0192;  // low 16 bits of 0x1000

// Abort connection option code 0x6007 (int16): what the power stage does when the drive loses
// its master (heartbeat consumer timeout; in the emulator also NMT stop / pre-operational or
// reset communication while enabled). Values 2 and 3 act as that controlword command would.
// Negative values are manufacturer-specific, 4..32767 reserved. CiA 402 default: 1.
enum class AbortConnection : std::int16_t {
  no_action = 0,
  fault_signal = 1,
  disable_voltage = 2,
  quick_stop = 3,
};
inline constexpr AbortConnection kAbortConnectionDefault = AbortConnection::fault_signal;
// "no action", "fault signal", ...; "manufacturer-specific" / "reserved" outside 0..3.
const char* to_string(AbortConnection a);

// Statusword 0x6041 bits.
namespace sw {
inline constexpr std::uint16_t kReadyToSwitchOn = 1U << 0;
inline constexpr std::uint16_t kSwitchedOn = 1U << 1;
inline constexpr std::uint16_t kOperationEnabled = 1U << 2;
inline constexpr std::uint16_t kFault = 1U << 3;
inline constexpr std::uint16_t kVoltageEnabled = 1U << 4;
inline constexpr std::uint16_t kQuickStop = 1U << 5;  // 0 = quick stop active
inline constexpr std::uint16_t kSwitchOnDisabled = 1U << 6;
inline constexpr std::uint16_t kWarning = 1U << 7;
inline constexpr std::uint16_t kRemote = 1U << 9;
inline constexpr std::uint16_t kTargetReached = 1U << 10;
inline constexpr std::uint16_t kInternalLimit = 1U << 11;
}  // namespace sw

// Controlword 0x6040 commands (bits 0..3 and 7; bits 4..6, 8 are mode-specific and zero here).
namespace cw {
inline constexpr std::uint16_t kDisableVoltage = 0x0000;
inline constexpr std::uint16_t kQuickStop = 0x0002;
inline constexpr std::uint16_t kShutdown = 0x0006;
inline constexpr std::uint16_t kSwitchOn = 0x0007;
inline constexpr std::uint16_t kDisableOperation = 0x0007;
inline constexpr std::uint16_t kEnableOperation = 0x000F;
inline constexpr std::uint16_t kFaultReset = 0x0080;  // acts on the rising edge of bit 7
inline constexpr std::uint16_t kFaultResetBit = 0x0080;
}  // namespace cw

// Statusword -> state, using the CiA 402 bit-mask table (mask 0x4F or 0x6F).
DriveState decode_statusword(std::uint16_t statusword);
// The canonical statusword bits for a state (bits 0..6); `unknown` gives 0.
std::uint16_t encode_statusword(DriveState state);
const char* to_string(DriveState s);

// Controlword command as a drive decodes it (bit 7 is handled separately as an edge).
enum class Command : std::uint8_t {
  disable_voltage,
  quick_stop,
  shutdown,
  switch_on,  // == disable operation when in operation enabled
  enable_operation,
};
Command decode_controlword(std::uint16_t controlword);

// Drive side: the state after applying `controlword` in `current`, one transition per call
// (T2..T12, T15 of CiA 402; the drive-internal T0/T1, T13/T14 and the end of quick stop are
// driven by the drive itself). fault_reset_edge: bit 7 went 0 -> 1 with this controlword.
// fault_cause_present: whether the cause of a fault is still there (reset then does nothing).
DriveState next_state(DriveState current, std::uint16_t controlword, bool fault_reset_edge,
                      bool fault_cause_present);

// Master side: one per drive. step() is called once per cycle with the latest statusword and
// returns the controlword to send. No allocation, no blocking.
//  enable      : switch on disabled -> 0x06, ready -> 0x07, switched on / enabled -> 0x0F;
//                quick stop active -> 0x00 (leave it via switch on disabled, then re-enable);
//                fault -> 0x00 (a fault is never reset implicitly: request fault_reset).
//                One enable request enables once: a drive that left operation enabled on its
//                own while enable was requested gets 0x00 until the request changes (a
//                drop-out is the monitor's to judge, never re-enabled behind its back).
//  disable     : 0x06 (shutdown: drive function off, stays ready to switch on); 0x00 in
//                fault / quick stop.
//  quick_stop  : 0x02; 0x00 in fault states.
//  fault_reset : in fault: 0x00 for one cycle, then 0x80 (rising edge), held until the
//                statusword leaves fault (confirmation); retried with a fresh edge when the
//                drive is still in fault after retry_ns. Outside fault: 0x00.
class PowerStateMachine {
 public:
  PowerStateMachine() = default;
  explicit PowerStateMachine(std::int64_t fault_reset_retry_ns) : retry_ns_(fault_reset_retry_ns) {}

  std::uint16_t step(hal::DriveRequest request, std::uint16_t statusword, std::int64_t now_ns);

  std::uint16_t last_controlword() const { return last_cw_; }
  // True once a fault reset was seen to take the drive out of fault; cleared by the next fault.
  bool fault_reset_confirmed() const { return reset_confirmed_; }
  // The drive left operation enabled by itself during this enable request (held off since).
  bool dropped_out() const { return enabled_in_request_ && last_cw_ == cw::kDisableVoltage; }
  int fault_reset_attempts() const { return reset_attempts_; }
  void reset() { *this = PowerStateMachine(retry_ns_); }

 private:
  std::uint16_t fault_reset_step(DriveState s, std::int64_t now_ns);

  std::int64_t retry_ns_ = 100'000'000;
  std::uint16_t last_cw_ = cw::kDisableVoltage;
  bool reset_armed_ = false;  // bit 7 was low last cycle within this fault-reset request
  bool reset_edge_sent_ = false;
  std::int64_t reset_edge_ns_ = 0;
  bool reset_confirmed_ = false;
  bool was_fault_ = false;
  int reset_attempts_ = 0;
  bool enabled_in_request_ = false;  // operation enabled was reached in this enable request
};

}  // namespace tandem::canopen
