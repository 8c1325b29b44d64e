#pragma once
// The simulated operator: what a person at the robot does in a simulated run. From arm_at_ns on
// (HAL clock) it waits for the ready lamp and presses arm, once; it presses disarm at
// disarm_at_ns (0 = never). It never resets a fault or re-arms: after a fault or a completed
// stop the run is over, as in every simulated task.
#include <cstdint>

#include "hal/clock.hpp"
#include "hal/operator_input.hpp"

namespace tandem::sim {

class ScriptedOperator final : public hal::OperatorInput {
 public:
  ScriptedOperator(const hal::Clock& clock, std::int64_t arm_at_ns, std::int64_t disarm_at_ns = 0)
      : clock_(clock), arm_at_ns_(arm_at_ns), disarm_at_ns_(disarm_at_ns) {}

  hal::Status read(hal::OperatorInputs& out) override {
    out = hal::OperatorInputs{};
    const std::int64_t now = clock_.now_ns();
    if (!armed_once_ && ready_ && now >= arm_at_ns_) {
      out.command = hal::OperatorCommand::arm;
    } else if (armed_once_ && !disarmed_ && disarm_at_ns_ > 0 && now >= disarm_at_ns_) {
      out.command = hal::OperatorCommand::disarm;
      disarmed_ = true;
    }
    return hal::Status::ok;
  }
  void publish(const hal::OperatorStatus& s) override {
    ready_ = s.state == hal::ArmState::ready;
    if (s.state == hal::ArmState::armed) armed_once_ = true;
  }

 private:
  const hal::Clock& clock_;
  std::int64_t arm_at_ns_, disarm_at_ns_;
  bool ready_ = false, armed_once_ = false, disarmed_ = false;
};

}  // namespace tandem::sim
