#pragma once
// The operator's panel as a CANopen node: a CiA 401-style digital input module whose first
// input byte (object 0x6000:01, mapped to TPDO1 at 0x180 + id, sent on change and by an event
// timer) carries the buttons, and whose heartbeat (0x700 + id) says it is alive.
//   bit 0  e-stop contact, normally closed: 1 = released (a broken wire reads as pressed)
//   bit 1  enable / dead-man button held
//   bit 2  arm button, bit 3 reset button, bit 4 disarm button (a rising edge is the command)
// Fail-safe: no heartbeat or no TPDO1 within their timeouts, or the node not operational, is a
// lost input: read() returns failed and reports the e-stop pressed (the tick latches
// operator_input_lost as well).
#include <cstdint>

#include "hal/can_bus.hpp"
#include "hal/canopen/cia301.hpp"
#include "hal/canopen/sdo_client.hpp"
#include "hal/clock.hpp"
#include "hal/operator_input.hpp"

namespace tandem::canopen {

namespace panel {
inline constexpr std::uint8_t kEstopReleased = 0x01;
inline constexpr std::uint8_t kEnableHeld = 0x02;
inline constexpr std::uint8_t kArm = 0x04;
inline constexpr std::uint8_t kReset = 0x08;
inline constexpr std::uint8_t kDisarm = 0x10;
}  // namespace panel

struct InputNodeConfig {
  std::uint8_t node_id = 10;
  std::int64_t heartbeat_timeout_ns = 200'000'000;  // the node produces every 50 ms
  std::int64_t tpdo_timeout_ns = 200'000'000;       // its event timer: 50 ms
};

// Master side. Frames reach it through on_frame() on the loop thread (the CANopen master passes
// on what it does not consume); read() turns them into the operator's inputs. No allocation.
class CanInputNode final : public hal::OperatorInput, public FrameSink {
 public:
  CanInputNode(const hal::Clock& clock, const InputNodeConfig& config)
      : clock_(clock), config_(config) {}
  void on_frame(const hal::CanFrame& f) override;
  hal::Status read(hal::OperatorInputs& out) override;
  void publish(const hal::OperatorStatus&) override {}  // no lamp output modelled
  std::uint8_t inputs() const { return inputs_; }

 private:
  const hal::Clock& clock_;
  InputNodeConfig config_;
  std::uint8_t inputs_ = 0;    // last TPDO1 byte 0
  std::uint8_t consumed_ = 0;  // button bits whose rising edge was already delivered
  bool tpdo_seen_ = false, heartbeat_seen_ = false;
  std::int64_t last_tpdo_ns_ = 0, last_heartbeat_ns_ = 0;
  NmtState nmt_ = NmtState::boot_up;
};

// Node side (the simulated panel, served by tandem-drive-sim): boot-up, NMT slave, heartbeat and
// TPDO1 every period_ns while operational (TPDO1 also at once when the inputs change).
class InputNodeEmulator {
 public:
  InputNodeEmulator(std::uint8_t node_id, hal::CanBus& bus, std::int64_t period_ns = 50'000'000)
      : node_(node_id), bus_(bus), period_ns_(period_ns) {}
  void set_inputs(std::uint8_t bits, std::int64_t now_ns);
  void on_frame(const hal::CanFrame& f, std::int64_t now_ns);
  void advance_to(std::int64_t now_ns);
  NmtState nmt_state() const { return nmt_; }
  std::uint8_t inputs() const { return inputs_; }

 private:
  void send_tpdo();
  std::uint8_t node_;
  hal::CanBus& bus_;
  std::int64_t period_ns_;
  std::uint8_t inputs_ = panel::kEstopReleased | panel::kEnableHeld;
  NmtState nmt_ = NmtState::boot_up;
  bool booted_ = false;
  std::int64_t next_ns_ = 0;
};

}  // namespace tandem::canopen
