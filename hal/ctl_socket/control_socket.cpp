#include "hal/ctl_socket/control_socket.hpp"

#include <fcntl.h>
#include <grp.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <vector>

namespace tandem::ctlsock {
namespace {

std::string errno_text(int e) {
  return std::string(std::strerror(e));
}

bool make_address(const std::string& path, sockaddr_un& a, std::string& error) {
  std::memset(&a, 0, sizeof a);
  a.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof a.sun_path) {
    error = "control socket path '" + path + "': expected 1.." +
            std::to_string(sizeof a.sun_path - 1) + " characters";
    return false;
  }
  std::memcpy(a.sun_path, path.c_str(), path.size() + 1);
  return true;
}

void set_timeout(int fd, std::chrono::milliseconds t) {
  timeval tv{};
  tv.tv_sec = static_cast<time_t>(t.count() / 1000);
  tv.tv_usec = static_cast<suseconds_t>((t.count() % 1000) * 1000);
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
}

// One line (without the newline), at most `max` bytes; false on timeout, error or EOF first.
bool read_line(int fd, std::string& out, std::size_t max) {
  out.clear();
  char c = 0;
  while (out.size() < max) {
    const ssize_t n = ::read(fd, &c, 1);
    if (n == 1) {
      if (c == '\n') return true;
      out.push_back(c);
    } else if (n == 0) {
      return !out.empty();
    } else if (errno != EINTR) {
      return false;
    }
  }
  return true;
}

bool write_all(int fd, const std::string& s) {
  std::size_t done = 0;
  while (done < s.size()) {
    const ssize_t n = ::write(fd, s.data() + done, s.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<std::size_t>(n);
  }
  return true;
}

bool parse_command(const std::string& s, hal::OperatorCommand& c) {
  for (hal::OperatorCommand k : {hal::OperatorCommand::arm, hal::OperatorCommand::disarm,
                                 hal::OperatorCommand::reset, hal::OperatorCommand::estop}) {
    if (s == hal::to_string(k)) {
      c = k;
      return true;
    }
  }
  return false;
}

}  // namespace

bool ControlSocket::start(std::string& error) {
  const std::string& path = options_.path;
  sockaddr_un addr{};
  if (!make_address(path, addr, error)) return false;
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0) {
    if (!S_ISSOCK(st.st_mode)) {
      error = "control socket '" + path + "': the path exists and is not a socket";
      return false;
    }
    std::string reply, ignored;
    if (request(path, "status", reply, ignored, std::chrono::milliseconds(500))) {
      error = "control socket '" + path + "': another firmware is listening on it";
      return false;
    }
    ::unlink(path.c_str());  // left over from a process that died
  }
  listen_fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (listen_fd_ < 0) {
    error = "control socket '" + path + "': socket(): " + errno_text(errno);
    return false;
  }
  if (::bind(listen_fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    error = "control socket '" + path + "': bind(): " + errno_text(errno) +
            " (does the directory exist and is it writable?)";
    stop();
    return false;
  }
  bound_ = true;  // from here on the file is ours to remove
  gid_t gid = static_cast<gid_t>(-1);
  if (!options_.group.empty()) {
    std::vector<char> buf(16384);
    group g{};
    group* found = nullptr;
    if (getgrnam_r(options_.group.c_str(), &g, buf.data(), buf.size(), &found) != 0 ||
        found == nullptr) {
      error = "control socket '" + path + "': group '" + options_.group + "' does not exist";
      stop();
      return false;
    }
    gid = found->gr_gid;
  }
  if (::chmod(path.c_str(), 0660) != 0 ||
      (gid != static_cast<gid_t>(-1) && ::chown(path.c_str(), static_cast<uid_t>(-1), gid) != 0)) {
    error = "control socket '" + path + "': setting mode 0660 / group '" + options_.group +
            "': " + errno_text(errno);
    stop();
    return false;
  }
  if (::listen(listen_fd_, 4) != 0 || ::pipe2(wake_fd_, O_CLOEXEC) != 0) {
    error = "control socket '" + path + "': listen(): " + errno_text(errno);
    stop();
    return false;
  }
  thread_ = std::thread([this] { serve(); });
  return true;
}

void ControlSocket::stop() {
  if (thread_.joinable()) {
    const char b = 1;
    (void)!::write(wake_fd_[1], &b, 1);
    thread_.join();
  }
  for (int* fd : {&listen_fd_, &wake_fd_[0], &wake_fd_[1]}) {
    if (*fd >= 0) ::close(*fd);
    *fd = -1;
  }
  // Only a file this object bound: a start() refused because another firmware listens there
  // must not take that firmware's socket away.
  if (bound_) {
    struct stat st {};
    if (::lstat(options_.path.c_str(), &st) == 0 && S_ISSOCK(st.st_mode)) {
      ::unlink(options_.path.c_str());
    }
    bound_ = false;
  }
}

hal::Status ControlSocket::read(hal::OperatorInputs& out) {
  out = hal::OperatorInputs{};
  if (box_.load(std::memory_order_relaxed) != 0) {
    const std::uint64_t w = box_.exchange(0, std::memory_order_acq_rel);
    if (w != 0) {
      taken_ = w >> 8;
      out.command = static_cast<hal::OperatorCommand>(w & 0xffu);
    }
  }
  return hal::Status::ok;
}

void ControlSocket::publish(const hal::OperatorStatus& s) {
  state_.store(static_cast<std::uint8_t>(s.state), std::memory_order_relaxed);
  safety_state_.store(s.safety_state, std::memory_order_relaxed);
  fault_count_.store(s.fault_count, std::memory_order_relaxed);
  first_fault_.store(s.first_fault, std::memory_order_relaxed);
  tick_.store(s.tick, std::memory_order_relaxed);
  last_command_.store(static_cast<std::uint8_t>(s.last_command), std::memory_order_relaxed);
  last_accepted_.store(s.last_accepted, std::memory_order_relaxed);
  last_reason_.store(s.last_reason, std::memory_order_relaxed);
  answered_.store(s.answered, std::memory_order_relaxed);
  // Everything the server reads for a command's reply is stored before this release.
  answered_upto_.store(taken_, std::memory_order_release);
  published_.store(true, std::memory_order_release);
}

hal::OperatorStatus ControlSocket::snapshot() const {
  hal::OperatorStatus s;
  s.state = static_cast<hal::ArmState>(state_.load(std::memory_order_relaxed));
  s.safety_state = safety_state_.load(std::memory_order_relaxed);
  s.fault_count = fault_count_.load(std::memory_order_relaxed);
  s.first_fault = first_fault_.load(std::memory_order_relaxed);
  s.tick = tick_.load(std::memory_order_relaxed);
  s.last_command = static_cast<hal::OperatorCommand>(last_command_.load(std::memory_order_relaxed));
  s.last_accepted = last_accepted_.load(std::memory_order_relaxed);
  s.last_reason = last_reason_.load(std::memory_order_relaxed);
  s.answered = answered_.load(std::memory_order_relaxed);
  return s;
}

std::string ControlSocket::describe(const hal::OperatorStatus& s) {
  return std::string("state=") + hal::to_string(s.state) + " safety=" + s.safety_state +
         " faults=" + std::to_string(s.fault_count) +
         " first_fault=" + (s.first_fault[0] != '\0' ? s.first_fault : "-") +
         " tick=" + std::to_string(s.tick);
}

std::string ControlSocket::handle(const std::string& line) {
  std::string cmd = line;
  while (!cmd.empty() && (cmd.back() == '\r' || cmd.back() == ' ')) cmd.pop_back();
  if (cmd == "status") {
    if (!published_.load(std::memory_order_acquire)) return "ok status state=starting";
    return "ok status " + describe(snapshot());
  }
  hal::OperatorCommand c{};
  if (!parse_command(cmd, c)) {
    return "error unknown command '" + cmd + "' (expected arm, disarm, reset, estop or status)";
  }
  const std::uint64_t n = ++next_seq_;
  const std::uint64_t word = (n << 8) | static_cast<std::uint8_t>(c);
  box_.store(word, std::memory_order_release);
  auto give_up = std::chrono::steady_clock::now() + options_.reply_timeout;
  bool taken = false;
  while (answered_upto_.load(std::memory_order_acquire) != n) {
    if (std::chrono::steady_clock::now() > give_up) {
      std::uint64_t expected = word;
      if (!taken && box_.compare_exchange_strong(expected, 0, std::memory_order_acq_rel)) {
        return "error no answer within " + std::to_string(options_.reply_timeout.count()) +
               " ms: the control loop is not running (the command was withdrawn)";
      }
      if (taken) return "error the control loop took the command but did not answer";
      taken = true;  // the loop took it just now: its answer is one tick away
      give_up = std::chrono::steady_clock::now() + std::chrono::seconds(1);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  const hal::OperatorStatus s = snapshot();
  return std::string(s.last_accepted ? "ok " : "refused ") + s.last_reason + ": " + describe(s);
}

void ControlSocket::serve() {
  for (;;) {
    pollfd fds[2] = {{listen_fd_, POLLIN, 0}, {wake_fd_[0], POLLIN, 0}};
    if (::poll(fds, 2, -1) < 0) {
      if (errno == EINTR) continue;
      return;
    }
    if ((fds[1].revents & POLLIN) != 0) return;
    if ((fds[0].revents & POLLIN) == 0) continue;
    const int client = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
    if (client < 0) continue;
    set_timeout(client, std::chrono::milliseconds(1000));
    std::string line;
    if (read_line(client, line, 64)) write_all(client, handle(line) + "\n");
    ::close(client);
  }
}

bool request(const std::string& path, const std::string& command, std::string& reply,
             std::string& error, std::chrono::milliseconds timeout) {
  sockaddr_un addr{};
  if (!make_address(path, addr, error)) return false;
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    error = "socket(): " + errno_text(errno);
    return false;
  }
  set_timeout(fd, timeout);
  bool ok = false;
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    const int e = errno;
    error = "control socket '" + path + "': " + errno_text(e) +
            (e == ENOENT || e == ECONNREFUSED ? " (is the firmware running?)" : "") +
            (e == EACCES ? " (not in the service's group?)" : "");
  } else if (!write_all(fd, command + "\n")) {
    error = "control socket '" + path + "': write: " + errno_text(errno);
  } else if (!read_line(fd, reply, 4096)) {
    error =
        "control socket '" + path + "': no reply within " + std::to_string(timeout.count()) + " ms";
  } else {
    ok = true;
  }
  ::close(fd);
  return ok;
}

}  // namespace tandem::ctlsock
