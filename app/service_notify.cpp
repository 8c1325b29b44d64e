#include "app/service_notify.hpp"

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>

namespace tandem::app {

bool notify_systemd(const std::string& message) {
  const char* path = std::getenv("NOTIFY_SOCKET");
  if (path == nullptr || path[0] == '\0') return false;
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  const std::size_t n = std::strlen(path);
  if (n >= sizeof addr.sun_path) return false;
  std::memcpy(addr.sun_path, path, n);
  if (addr.sun_path[0] == '@') addr.sun_path[0] = '\0';  // abstract namespace
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;
  const auto len = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + n);
  const bool ok = ::sendto(fd, message.data(), message.size(), MSG_NOSIGNAL,
                           reinterpret_cast<const sockaddr*>(&addr),
                           len) == static_cast<ssize_t>(message.size());
  ::close(fd);
  return ok;
}

bool ServiceNotifier::start() {
  const char* sock = std::getenv("NOTIFY_SOCKET");
  if (sock == nullptr || sock[0] == '\0') return false;
  const char* wd = std::getenv("WATCHDOG_USEC");
  const long long watchdog_us = wd != nullptr ? std::atoll(wd) : 0;
  thread_ = std::thread([this, watchdog_us] {
    // READY once the first tick has run: start-up (CAN boot, SDO) is over and the loop is live.
    while (!stop_.load() && ticks_.load(std::memory_order_relaxed) == 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (stop_.load()) return;
    notify_systemd("READY=1\nSTATUS=control loop running");
    if (watchdog_us <= 0) return;
    const auto every = std::chrono::microseconds(watchdog_us / 2);
    std::uint64_t last = ticks_.load(std::memory_order_relaxed);
    auto next = std::chrono::steady_clock::now() + every;
    while (!stop_.load()) {
      std::this_thread::sleep_until(
          std::min(next, std::chrono::steady_clock::now() + std::chrono::milliseconds(20)));
      if (std::chrono::steady_clock::now() < next) continue;
      next += every;
      const std::uint64_t now = ticks_.load(std::memory_order_relaxed);
      const bool tripped = tripped_ != nullptr && tripped_->load(std::memory_order_relaxed);
      // A stalled or tripped loop gets no ping: systemd's WatchdogSec then acts on its own.
      if (now != last && !tripped && notify_systemd("WATCHDOG=1")) ++pings_;
      last = now;
    }
  });
  return true;
}

void ServiceNotifier::stop() {
  if (!thread_.joinable()) return;
  stop_.store(true);
  thread_.join();
  notify_systemd("STOPPING=1");
}

}  // namespace tandem::app
