#pragma once
// Two operator inputs as one: the panel on the bus (buttons, e-stop) and the control socket.
// An e-stop on either is an e-stop, enable must be held on the panel (the socket has none), a
// lost panel is a lost input. Commands: the panel's first; while it has one, the socket's
// waits in its mailbox for the next tick, so every command gets its own answer. Both see the
// published status.
#include <memory>

#include "hal/operator_input.hpp"

namespace tandem::app {

class OperatorPair final : public hal::OperatorInput {
 public:
  OperatorPair(std::unique_ptr<hal::OperatorInput> panel, hal::OperatorInput& socket)
      : panel_(std::move(panel)), socket_(socket) {}
  hal::Status read(hal::OperatorInputs& out) override {
    const hal::Status ps = panel_->read(out);
    if (out.command == hal::OperatorCommand::none) {
      hal::OperatorInputs s;
      const hal::Status ss = socket_.read(s);
      out.command = s.command;
      out.estop = out.estop || s.estop;
      if (ss != hal::Status::ok && ps == hal::Status::ok) return ss;
    }
    return ps;
  }
  void publish(const hal::OperatorStatus& status) override {
    panel_->publish(status);
    socket_.publish(status);
  }

 private:
  std::unique_ptr<hal::OperatorInput> panel_;
  hal::OperatorInput& socket_;
};

}  // namespace tandem::app
