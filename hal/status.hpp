#pragma once
#include <cstdint>

namespace tandem::hal {

// Every HAL read/write reports what happened; callers (the safety monitor) decide what it means.
// A stale or failed read is never hidden behind old data.
enum class Status : std::uint8_t {
  ok,
  stale,        // data is older than the backend's freshness bound
  failed,       // the device did not answer or the transfer failed
  invalid_arg,  // the caller passed something out of range (arm index, non-finite value)
};

constexpr const char* to_string(Status s) {
  switch (s) {
    case Status::ok: return "ok";
    case Status::stale: return "stale";
    case Status::failed: return "failed";
    case Status::invalid_arg: return "invalid_arg";
  }
  return "unknown";
}

}  // namespace tandem::hal
