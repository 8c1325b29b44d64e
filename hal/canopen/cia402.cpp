#include "hal/canopen/cia402.hpp"

namespace tandem::canopen {

DriveState decode_statusword(std::uint16_t s) {
  // CiA 402 table 30: states with a 0x4F mask do not define the quick-stop bit.
  switch (s & 0x4F) {
    case 0x00:
      return DriveState::not_ready_to_switch_on;
    case 0x40:
      return DriveState::switch_on_disabled;
    case 0x0F:
      return DriveState::fault_reaction_active;
    case 0x08:
      return DriveState::fault;
    default:
      break;
  }
  switch (s & 0x6F) {
    case 0x21:
      return DriveState::ready_to_switch_on;
    case 0x23:
      return DriveState::switched_on;
    case 0x27:
      return DriveState::operation_enabled;
    case 0x07:
      return DriveState::quick_stop_active;
    default:
      return DriveState::unknown;
  }
}

std::uint16_t encode_statusword(DriveState state) {
  switch (state) {
    case DriveState::not_ready_to_switch_on:
      return 0x0000;
    case DriveState::switch_on_disabled:
      return 0x0040;
    case DriveState::ready_to_switch_on:
      return 0x0031;
    case DriveState::switched_on:
      return 0x0033;
    case DriveState::operation_enabled:
      return 0x0037;
    case DriveState::quick_stop_active:
      return 0x0017;
    case DriveState::fault_reaction_active:
      return 0x001F;
    case DriveState::fault:
      return 0x0008;
    case DriveState::unknown:
      return 0x0000;
  }
  return 0x0000;
}

const char* to_string(DriveState s) {
  switch (s) {
    case DriveState::not_ready_to_switch_on:
      return "not ready to switch on";
    case DriveState::switch_on_disabled:
      return "switch on disabled";
    case DriveState::ready_to_switch_on:
      return "ready to switch on";
    case DriveState::switched_on:
      return "switched on";
    case DriveState::operation_enabled:
      return "operation enabled";
    case DriveState::quick_stop_active:
      return "quick stop active";
    case DriveState::fault_reaction_active:
      return "fault reaction active";
    case DriveState::fault:
      return "fault";
    case DriveState::unknown:
      return "unknown";
  }
  return "unknown";
}

const char* to_string(AbortConnection a) {
  switch (a) {
    case AbortConnection::no_action:
      return "no action";
    case AbortConnection::fault_signal:
      return "fault signal";
    case AbortConnection::disable_voltage:
      return "disable voltage";
    case AbortConnection::quick_stop:
      return "quick stop";
  }
  return static_cast<std::int16_t>(a) < 0 ? "manufacturer-specific" : "reserved";
}

Command decode_controlword(std::uint16_t c) {
  if ((c & 0x02) == 0) return Command::disable_voltage;  // 0xxx xx0x
  if ((c & 0x04) == 0) return Command::quick_stop;       // 0xxx x01x
  if ((c & 0x01) == 0) return Command::shutdown;         // 0xxx x110
  if ((c & 0x08) == 0) return Command::switch_on;        // 0xxx 0111
  return Command::enable_operation;                      // 0xxx 1111
}

DriveState next_state(DriveState current, std::uint16_t controlword, bool fault_reset_edge,
                      bool fault_cause_present) {
  const Command c = decode_controlword(controlword);
  switch (current) {
    case DriveState::switch_on_disabled:
      return c == Command::shutdown ? DriveState::ready_to_switch_on : current;  // T2
    case DriveState::ready_to_switch_on:
      // 0x0F in "ready" takes T3 first; T4 follows on the next cycle with the same command.
      if (c == Command::switch_on || c == Command::enable_operation)
        return DriveState::switched_on;  // T3
      if (c == Command::disable_voltage || c == Command::quick_stop)
        return DriveState::switch_on_disabled;  // T7
      return current;
    case DriveState::switched_on:
      if (c == Command::enable_operation) return DriveState::operation_enabled;  // T4
      if (c == Command::shutdown) return DriveState::ready_to_switch_on;         // T6
      if (c == Command::disable_voltage || c == Command::quick_stop)
        return DriveState::switch_on_disabled;  // T10
      return current;
    case DriveState::operation_enabled:
      switch (c) {
        case Command::switch_on:
          return DriveState::switched_on;  // T5
        case Command::shutdown:
          return DriveState::ready_to_switch_on;  // T8
        case Command::disable_voltage:
          return DriveState::switch_on_disabled;  // T9
        case Command::quick_stop:
          return DriveState::quick_stop_active;  // T11
        case Command::enable_operation:
          return current;
      }
      return current;
    case DriveState::quick_stop_active:
      // T12 on disable voltage; the drive ends quick stop by itself once stopped (option 2).
      return c == Command::disable_voltage ? DriveState::switch_on_disabled : current;
    case DriveState::fault:
      return fault_reset_edge && !fault_cause_present ? DriveState::switch_on_disabled  // T15
                                                      : current;
    case DriveState::not_ready_to_switch_on:
    case DriveState::fault_reaction_active:
    case DriveState::unknown:
      return current;
  }
  return current;
}

std::uint16_t PowerStateMachine::step(hal::DriveRequest request, std::uint16_t statusword,
                                      std::int64_t now_ns) {
  const DriveState s = decode_statusword(statusword);
  const bool in_fault = s == DriveState::fault || s == DriveState::fault_reaction_active;
  if (in_fault && !was_fault_) reset_confirmed_ = false;
  was_fault_ = in_fault;

  std::uint16_t out = cw::kDisableVoltage;
  if (request != hal::DriveRequest::enable) enabled_in_request_ = false;
  if (request == hal::DriveRequest::enable && enabled_in_request_ &&
      s != DriveState::operation_enabled) {
    out = cw::kDisableVoltage;  // dropped out: hold it off until the request changes
  } else if (request == hal::DriveRequest::fault_reset) {
    out = fault_reset_step(s, now_ns);
  } else {
    reset_edge_sent_ = false;
    reset_armed_ = false;
    if (in_fault) {
      out = cw::kDisableVoltage;
    } else if (request == hal::DriveRequest::quick_stop) {
      out = cw::kQuickStop;
    } else if (request == hal::DriveRequest::disable) {
      out = s == DriveState::quick_stop_active ? cw::kDisableVoltage : cw::kShutdown;
    } else {  // enable
      switch (s) {
        case DriveState::switch_on_disabled:
          out = cw::kShutdown;
          break;
        case DriveState::ready_to_switch_on:
          out = cw::kSwitchOn;
          break;
        case DriveState::switched_on:
          out = cw::kEnableOperation;
          break;
        case DriveState::operation_enabled:
          enabled_in_request_ = true;
          out = cw::kEnableOperation;
          break;
        default:
          out = cw::kDisableVoltage;
          break;  // not ready, quick stop, unknown
      }
    }
  }
  last_cw_ = out;
  return out;
}

std::uint16_t PowerStateMachine::fault_reset_step(DriveState s, std::int64_t now_ns) {
  if (s == DriveState::fault) {
    if (!reset_edge_sent_) {
      // A rising edge needs bit 7 low first. The drive's last controlword may not be ours (a
      // restarted master), so one low cycle inside this request always precedes the edge.
      if (!reset_armed_) {
        reset_armed_ = true;
        return cw::kDisableVoltage;
      }
      reset_armed_ = false;
      reset_edge_sent_ = true;
      reset_edge_ns_ = now_ns;
      ++reset_attempts_;
      return cw::kFaultReset;
    }
    if (now_ns - reset_edge_ns_ >= retry_ns_) {
      reset_edge_sent_ = false;  // still in fault: drop bit 7 so that the next cycle is an edge
      reset_armed_ = true;
      return cw::kDisableVoltage;
    }
    return cw::kFaultReset;
  }
  reset_armed_ = false;
  if (s == DriveState::fault_reaction_active) return cw::kDisableVoltage;  // wait for "fault"
  if (reset_edge_sent_ && s != DriveState::unknown) {
    reset_confirmed_ = true;
    reset_edge_sent_ = false;
  }
  return cw::kDisableVoltage;
}

}  // namespace tandem::canopen
