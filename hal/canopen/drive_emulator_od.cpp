// The drive emulator's object dictionary served by SDO (all but the PDO objects, which are in
// drive_emulator_pdo.cpp): split from drive_emulator.cpp to keep each file readable.
#include "hal/canopen/drive_emulator.hpp"

namespace tandem::canopen {
namespace {
constexpr std::int64_t kMs = 1'000'000;
}  // namespace

std::uint32_t DriveEmulator::sdo_read(std::uint16_t index, std::uint8_t sub, std::uint32_t& value,
                                      std::uint8_t& size) const {
  if (pdo_object(index)) return pdo_sdo_read(index, sub, value, size);
  if (joint_object(index)) return joint_sdo_read(index, sub, value, size);
  const bool sub0 = sub == 0;
  switch (index) {
    case 0x1000:
      value = params_.device_type;
      size = 4;
      break;
    case 0x1001:
      value = error_register_;
      size = 1;
      break;
    case 0x1016:
      if (sub == 0) {
        value = 1;
        size = 1;
        return 0;
      }
      if (sub != 1) return sdo_abort::kNoSubindex;
      value = consumer_hb_;
      size = 4;
      return 0;
    case 0x1017:
      value = producer_hb_ms_;
      size = 2;
      break;
    case 0x1029:
      if (sub > 1) return sdo_abort::kNoSubindex;
      value = sub == 0 ? 1U : static_cast<std::uint32_t>(comm_error_);  // sub 0: highest sub
      size = 1;
      return 0;
    case 0x6007:
      value = static_cast<std::uint16_t>(abort_connection_);
      size = 2;
      break;
    case 0x6040:
      value = controlword_;
      size = 2;
      break;
    case 0x6041:
      value = static_cast<std::uint16_t>(statusword() ^ sw_xor_);
      size = 2;
      break;
    case 0x6060:
    case 0x6061:
      value = static_cast<std::uint8_t>(mode_);
      size = 1;
      break;
    case 0x6064:
      value = static_cast<std::uint32_t>(position_units());
      size = 4;
      break;
    case 0x606C:
      value = static_cast<std::uint32_t>(velocity_units());
      size = 4;
      break;
    case 0x60FF:
      value = static_cast<std::uint32_t>(target_units_);
      size = 4;
      break;
    default:
      return sdo_abort::kNoObject;
  }
  return sub0 ? 0 : sdo_abort::kNoSubindex;
}

std::uint32_t DriveEmulator::sdo_write(std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                                       std::uint8_t size) {
  if (pdo_object(index)) return pdo_sdo_write(index, sub, value, size);
  if (joint_object(index)) return joint_sdo_write(index, sub, value, size);
  std::uint8_t want = 0;
  bool writable = true;
  switch (index) {
    case 0x1000:
      want = 4;
      writable = false;
      break;
    case 0x1001:
      want = 1;
      writable = false;
      break;
    case 0x1016:
      if (sub == 0) return sdo_abort::kReadOnly;
      want = 4;
      break;
    case 0x1029:
      if (sub == 0) return sdo_abort::kReadOnly;
      want = 1;
      break;
    case 0x1017:
    case 0x6007:
    case 0x6040:
      want = 2;
      break;
    case 0x6041:
      want = 2;
      writable = false;
      break;
    case 0x6060:
      want = 1;
      break;
    case 0x6061:
      want = 1;
      writable = false;
      break;
    case 0x6064:
    case 0x606C:
      want = 4;
      writable = false;
      break;
    case 0x60FF:
      want = 4;
      break;
    default:
      return sdo_abort::kNoObject;
  }
  if (sub != (index == 0x1016 || index == 0x1029 ? 1 : 0)) return sdo_abort::kNoSubindex;
  if (!writable) return sdo_abort::kReadOnly;
  if (size != 0 && size > want) return sdo_abort::kLengthTooHigh;
  if (size != 0 && size < want) return sdo_abort::kLengthTooLow;
  switch (index) {
    case 0x1016:
      consumer_hb_ = value;
      consumer_armed_ = false;  // monitoring restarts with the next heartbeat
      consumer_timed_out_ = false;
      break;
    case 0x1017:
      producer_hb_ms_ = static_cast<std::uint16_t>(value);
      next_hb_ns_ = now_ns_ + static_cast<std::int64_t>(producer_hb_ms_) * kMs;
      break;
    case 0x1029:
      if (value > static_cast<std::uint32_t>(CommErrorBehaviour::stopped))
        return sdo_abort::kInvalidValue;
      comm_error_ = static_cast<CommErrorBehaviour>(value);
      break;
    case 0x6007: {
      const auto code = static_cast<std::int16_t>(value & 0xFFFF);
      if (code < 0 || code > static_cast<std::int16_t>(AbortConnection::quick_stop))
        return sdo_abort::kInvalidValue;
      abort_connection_ = static_cast<AbortConnection>(code);
      break;
    }
    case 0x6040:
      apply_controlword(static_cast<std::uint16_t>(value));
      break;
    case 0x6060: {
      const auto m = static_cast<std::int8_t>(value & 0xFF);
      if (!mode_supported(m)) return sdo_abort::kInvalidValue;
      mode_ = m;
      break;
    }
    case 0x60FF:
      target_units_ = static_cast<std::int32_t>(value);
      break;
    default:
      break;
  }
  return 0;
}

}  // namespace tandem::canopen
