#pragma once
// Expedited SDO client (CiA 301, 1..4 byte objects) for start-up configuration. One transfer at
// a time; blocking with a timeout measured on hal::Clock (sleep_until_ns in poll steps, which in
// simulation advances the world). Frames that arrive while waiting and are not the awaited
// response go to a FrameSink, so boot-ups, heartbeats and EMCYs are not lost.
// Not for the real-time loop.
#include <cstdint>

#include "hal/can_bus.hpp"
#include "hal/canopen/cia301.hpp"
#include "hal/clock.hpp"

namespace tandem::canopen {

class FrameSink {
 public:
  virtual ~FrameSink() = default;
  virtual void on_frame(const hal::CanFrame& f) = 0;
};

enum class SdoError : std::uint8_t {
  ok,
  timeout,       // no response within the timeout
  aborted,       // the server answered with an abort (abort_code)
  send_failed,   // the bus refused the request
  bad_response,  // an answer the protocol does not allow here
  wrong_size,    // the server's upload indicated another size than the object's type
};
const char* to_string(SdoError e);

struct SdoResult {
  SdoError error = SdoError::ok;
  std::uint32_t abort_code = 0;
  bool ok() const { return error == SdoError::ok; }
  // "ok", "timeout", "aborted: <abort text>", ...: static strings only, for error messages.
  const char* detail() const {
    return error == SdoError::aborted ? sdo_abort_to_string(abort_code) : to_string(error);
  }
};

class SdoClient {
 public:
  SdoClient(hal::CanBus& bus, hal::Clock& clock, std::int64_t timeout_ns,
            std::int64_t poll_ns = 1'000'000)
      : bus_(bus), clock_(clock), timeout_ns_(timeout_ns), poll_ns_(poll_ns) {}

  void set_sink(FrameSink* sink) { sink_ = sink; }
  // Extra attempts after a timeout (start-up on a loaded host: a response later than the
  // timeout is not a missing drive). Expedited transfers are idempotent, so a repeat is safe; a
  // late answer to the abandoned attempt carries the same object and is as good as the new one.
  void set_retries(int retries) { retries_ = retries < 0 ? 0 : retries; }

  SdoResult download(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                     std::uint8_t size);
  // size_out: the size the server indicated (0 if it did not). When expected_size is non-zero
  // and the server indicated a different size, the result is wrong_size.
  SdoResult upload(std::uint8_t node, std::uint16_t index, std::uint8_t sub,
                   std::uint32_t& value_out, std::uint8_t expected_size = 0);

  std::uint64_t transfers() const { return transfers_; }
  std::uint64_t timeouts() const { return timeouts_; }
  std::uint64_t stale_responses() const { return stale_responses_; }

 private:
  SdoResult transfer(const hal::CanFrame& request, SdoKind expect, std::uint8_t node,
                     std::uint16_t index, std::uint8_t sub, SdoResponse& response);
  SdoResult attempt_transfer(const hal::CanFrame& request, SdoKind expect, std::uint8_t node,
                             std::uint16_t index, std::uint8_t sub, SdoResponse& response);

  hal::CanBus& bus_;
  hal::Clock& clock_;
  std::int64_t timeout_ns_;
  int retries_ = 0;
  std::int64_t poll_ns_;
  FrameSink* sink_ = nullptr;
  std::uint64_t transfers_ = 0;
  std::uint64_t timeouts_ = 0;
  std::uint64_t stale_responses_ = 0;
};

}  // namespace tandem::canopen
