#pragma once
// The operator's seam: arming commands and buttons in, what the robot is doing out. The robot
// never enables its drives by itself; it waits for an arm command here (issue 13).
#include <cstdint>

#include "hal/status.hpp"

namespace tandem::hal {

enum class OperatorCommand : std::uint8_t { none, arm, disarm, reset, estop };
constexpr const char* to_string(OperatorCommand c) {
  switch (c) {
    case OperatorCommand::none:
      return "none";
    case OperatorCommand::arm:
      return "arm";
    case OperatorCommand::disarm:
      return "disarm";
    case OperatorCommand::reset:
      return "reset";
    case OperatorCommand::estop:
      return "estop";
  }
  return "?";
}

// Read once per tick. Commands are one-shot: each one the operator gave is delivered once.
struct OperatorInputs {
  OperatorCommand command = OperatorCommand::none;
  bool estop = false;       // an e-stop is pressed now (a level, not an event)
  bool enable_held = true;  // the enable / dead-man button; true where the backend has none
};

// What the firmware did about the last command, and where it stands.
// disarmed: checks not (yet) passing; ready: disarmed, an arm command would be accepted;
// armed: drives enabled and commanded; stopping: a stop ramp runs; fault: latched, reset needed.
enum class ArmState : std::uint8_t { disarmed, ready, armed, stopping, fault };
constexpr const char* to_string(ArmState s) {
  switch (s) {
    case ArmState::disarmed:
      return "disarmed";
    case ArmState::ready:
      return "ready";
    case ArmState::armed:
      return "armed";
    case ArmState::stopping:
      return "stopping";
    case ArmState::fault:
      return "fault";
  }
  return "?";
}

struct OperatorStatus {
  ArmState state = ArmState::disarmed;
  const char* safety_state = "init";  // string literals only: read on other threads
  std::uint32_t fault_count = 0;
  const char* first_fault = "";  // name of the first latched fault, "" when none
  std::uint64_t tick = 0;
  // The answer to the command delivered most recently (count = how many were answered).
  std::uint32_t answered = 0;
  OperatorCommand last_command = OperatorCommand::none;
  bool last_accepted = false;
  const char* last_reason = "";  // why it was refused (or what it did), a literal
};

class OperatorInput {
 public:
  virtual ~OperatorInput() = default;
  // Loop thread, never blocks. failed: the input device is gone (the monitor treats that as an
  // e-stop).
  virtual Status read(OperatorInputs& out) = 0;
  // Loop thread, never blocks; called every tick after the command (if any) was handled.
  virtual void publish(const OperatorStatus& status) = 0;
};

}  // namespace tandem::hal
