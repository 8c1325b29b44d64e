#pragma once
// hal::OperatorInput over a local Unix domain stream socket: `tandem ctl arm|disarm|reset|
// estop|status` connects, writes one line, reads one line back and closes.
//
// - The socket file gets mode 0660 and, when `group` is set, that group: only the service's
//   user and its group may command the robot. A stale socket file (nobody listening) is
//   replaced; a live one is an error (a second firmware on the same robot).
// - One server thread (not real-time) accepts one client at a time and hands the command to the
//   loop through a single-slot mailbox of atomics; it waits (up to reply_timeout) until the loop
//   has answered that command and writes the answer: "ok <reason> state=<arm state> ..." or
//   "refused <reason> state=...". `status` is answered from the last published status without
//   involving the loop.
// - read() and publish() are the loop's: relaxed/acquire-release atomics, no lock, no
//   allocation, no system call.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>
#include <thread>

#include "hal/operator_input.hpp"

namespace tandem::ctlsock {

struct ControlSocketOptions {
  std::string path = "/run/tandem/ctl.sock";
  std::string group;  // "" = the process's own group
  std::chrono::milliseconds reply_timeout{2000};
};

class ControlSocket final : public hal::OperatorInput {
 public:
  explicit ControlSocket(ControlSocketOptions options) : options_(std::move(options)) {}
  ~ControlSocket() override { stop(); }
  ControlSocket(const ControlSocket&) = delete;
  ControlSocket& operator=(const ControlSocket&) = delete;

  // Creates the socket file and starts the server thread; false with a message naming the path
  // and the cause.
  bool start(std::string& error);
  void stop();  // idempotent; removes the socket file
  const std::string& path() const { return options_.path; }

  hal::Status read(hal::OperatorInputs& out) override;
  void publish(const hal::OperatorStatus& status) override;

  // The reply line for a published status (also used for `status`).
  static std::string describe(const hal::OperatorStatus& s);

 private:
  void serve();
  std::string handle(const std::string& line);
  hal::OperatorStatus snapshot() const;

  ControlSocketOptions options_;
  int listen_fd_ = -1;
  bool bound_ = false;  // the socket file was created by this object
  int wake_fd_[2] = {-1, -1};  // stop() writes here to end the accept wait
  std::thread thread_;
  // Mailbox: one word, (sequence << 8) | command, 0 = empty. The loop takes it with an exchange;
  // a server that gave up waiting takes it back with a compare-exchange, so a command that was
  // answered "no answer" can never run later.
  std::atomic<std::uint64_t> box_{0};
  std::uint64_t next_seq_ = 0;  // server only
  std::uint64_t taken_ = 0;     // loop only: sequence of the last command taken
  // Published by the loop (each field atomic; `answered_` last, with release).
  std::atomic<std::uint8_t> state_{0};
  std::atomic<const char*> safety_state_{"init"};
  std::atomic<std::uint32_t> fault_count_{0};
  std::atomic<const char*> first_fault_{""};
  std::atomic<std::uint64_t> tick_{0};
  std::atomic<std::uint8_t> last_command_{0};
  std::atomic<bool> last_accepted_{false};
  std::atomic<const char*> last_reason_{""};
  std::atomic<std::uint32_t> answered_{0};
  std::atomic<std::uint64_t> answered_upto_{0};  // the sequence the loop has answered
  std::atomic<bool> published_{false};
};

// The client side (`tandem ctl`): sends `command` and returns the reply line; false with
// `error` when the socket cannot be reached or does not answer in time.
bool request(const std::string& path, const std::string& command, std::string& reply,
             std::string& error,
             std::chrono::milliseconds timeout = std::chrono::milliseconds(5000));

}  // namespace tandem::ctlsock
