// The control socket (hal/ctl_socket): the request/answer protocol with a loop stand-in, the
// socket file's permissions, refusals of bad input, and a command that times out never running
// later.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <string>
#include <thread>

#include "hal/ctl_socket/control_socket.hpp"

using namespace tandem;
using namespace std::chrono_literals;

namespace {

std::string sock_path(const char* name) {
  return ::testing::TempDir() + "tandem_ctl_" + std::to_string(::getpid()) + "_" + name + ".sock";
}

// What the control tick does with each command, reduced to: arm is accepted once, the rest
// refused. Runs until `stop`.
void fake_loop(ctlsock::ControlSocket& s, std::atomic<bool>& stop, int& commands_seen) {
  hal::OperatorStatus st;
  st.safety_state = "ready";
  st.state = hal::ArmState::ready;
  while (!stop.load()) {
    hal::OperatorInputs in;
    s.read(in);
    if (in.command != hal::OperatorCommand::none) {
      ++commands_seen;
      ++st.answered;
      st.last_command = in.command;
      const bool arm = in.command == hal::OperatorCommand::arm && st.state == hal::ArmState::ready;
      st.last_accepted = arm;
      st.last_reason = arm ? "armed" : "already armed";
      if (arm) {
        st.state = hal::ArmState::armed;
        st.safety_state = "running";
      }
    }
    ++st.tick;
    s.publish(st);
    std::this_thread::sleep_for(1ms);
  }
}

}  // namespace

TEST(ControlSocket, CommandsAreAnsweredByTheLoop) {
  ctlsock::ControlSocketOptions o;
  o.path = sock_path("answer");
  ctlsock::ControlSocket s(o);
  std::string error;
  ASSERT_TRUE(s.start(error)) << error;
  struct stat st {};
  ASSERT_EQ(::stat(o.path.c_str(), &st), 0);
  EXPECT_TRUE(S_ISSOCK(st.st_mode));
  EXPECT_EQ(st.st_mode & 0777, 0660u);  // the service's user and group only

  std::atomic<bool> stop{false};
  int seen = 0;
  std::thread loop([&] { fake_loop(s, stop, seen); });
  std::string reply;
  ASSERT_TRUE(ctlsock::request(o.path, "arm", reply, error)) << error;
  EXPECT_EQ(reply.rfind("ok armed: state=armed safety=running faults=0", 0), 0u) << reply;
  ASSERT_TRUE(ctlsock::request(o.path, "arm", reply, error)) << error;
  EXPECT_EQ(reply.rfind("refused already armed: state=armed", 0), 0u) << reply;
  ASSERT_TRUE(ctlsock::request(o.path, "status", reply, error)) << error;
  EXPECT_EQ(reply.rfind("ok status state=armed", 0), 0u) << reply;
  ASSERT_TRUE(ctlsock::request(o.path, "launch", reply, error)) << error;
  EXPECT_EQ(reply, "error unknown command 'launch' (expected arm, disarm, reset, estop or status)");
  stop = true;
  loop.join();
  EXPECT_EQ(seen, 2);  // status and unknown commands never reach the loop
  s.stop();
  EXPECT_NE(::access(o.path.c_str(), F_OK), 0);  // removed
}

// Nobody answers (the loop is not running): the client is told, and the command is withdrawn,
// so a loop that starts later does not arm on a request the operator saw fail.
TEST(ControlSocket, AnUnansweredCommandIsWithdrawn) {
  ctlsock::ControlSocketOptions o;
  o.path = sock_path("withdrawn");
  o.reply_timeout = 200ms;
  ctlsock::ControlSocket s(o);
  std::string error, reply;
  ASSERT_TRUE(s.start(error)) << error;
  ASSERT_TRUE(ctlsock::request(o.path, "arm", reply, error)) << error;
  EXPECT_EQ(reply.rfind("error no answer within 200 ms", 0), 0u) << reply;
  hal::OperatorInputs in;
  s.read(in);
  EXPECT_EQ(in.command, hal::OperatorCommand::none);
}

TEST(ControlSocket, StartUpErrorsNameThePath) {
  std::string error;
  ctlsock::ControlSocketOptions o;
  o.path = "/nonexistent-dir/tandem.sock";
  ctlsock::ControlSocket a(o);
  EXPECT_FALSE(a.start(error));
  EXPECT_NE(error.find("/nonexistent-dir/tandem.sock"), std::string::npos) << error;

  o.path = sock_path("group");
  o.group = "no-such-group-tandem";
  ctlsock::ControlSocket b(o);
  EXPECT_FALSE(b.start(error));
  EXPECT_NE(error.find("group 'no-such-group-tandem' does not exist"), std::string::npos) << error;

  // A second firmware on the same socket is refused; the first keeps it.
  o.group.clear();
  o.path = sock_path("twice");
  ctlsock::ControlSocket first(o);
  ASSERT_TRUE(first.start(error)) << error;
  {
    ctlsock::ControlSocket second(o);
    EXPECT_FALSE(second.start(error));
    EXPECT_NE(error.find("another firmware is listening"), std::string::npos) << error;
  }
  std::string reply;  // the refused one, gone, left the first one's socket in place
  EXPECT_TRUE(ctlsock::request(o.path, "status", reply, error)) << error;

  // A regular file where the socket should be is never deleted.
  const std::string file = sock_path("file");
  std::FILE* f = std::fopen(file.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fclose(f);
  o.path = file;
  ctlsock::ControlSocket third(o);
  EXPECT_FALSE(third.start(error));
  EXPECT_NE(error.find("is not a socket"), std::string::npos) << error;
  EXPECT_EQ(::access(file.c_str(), F_OK), 0);
  ::unlink(file.c_str());

  EXPECT_FALSE(ctlsock::request(sock_path("nobody"), "status", error, error));
  EXPECT_NE(error.find("is the firmware running?"), std::string::npos) << error;
}
