#include "app/watchdog_device.hpp"

#include <fcntl.h>
#include <linux/watchdog.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>

namespace tandem::app {
namespace {

class LinuxWatchdog final : public KernelWatchdog {
 public:
  ~LinuxWatchdog() override {
    // Not closed by stop(): an exit this object did not see as orderly. Plain close keeps the
    // timer running (the kernel logs "watchdog did not stop!").
    if (fd_ >= 0) ::close(fd_);
  }
  bool open(const std::string& path, int timeout_s, int& actual_timeout_s, std::string& identity,
            bool& magic_close, std::string& error) override {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) {
      error =
          path + ": " + std::strerror(errno) + " (load a watchdog driver, e.g. modprobe softdog)";
      return false;
    }
    if (!S_ISCHR(st.st_mode)) {
      error = path + ": not a character device (expected a watchdog device)";
      return false;
    }
    fd_ = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd_ < 0) {
      error = path + ": " + std::strerror(errno) +
              (errno == EACCES ? " (the service's group needs write access: see docs/deployment.md)"
                               : "");
      return false;
    }
    watchdog_info info{};
    if (::ioctl(fd_, WDIOC_GETSUPPORT, &info) == 0) {
      identity.assign(reinterpret_cast<const char*>(info.identity),
                      strnlen(reinterpret_cast<const char*>(info.identity), sizeof info.identity));
      magic_close = (info.options & WDIOF_MAGICCLOSE) != 0;
      if ((info.options & WDIOF_SETTIMEOUT) == 0) {
        error = path + ": the driver cannot set its timeout (WDIOF_SETTIMEOUT)";
        close_disarmed();
        return false;
      }
    }
    int t = timeout_s;
    if (::ioctl(fd_, WDIOC_SETTIMEOUT, &t) != 0 || ::ioctl(fd_, WDIOC_GETTIMEOUT, &t) != 0) {
      error = path + ": setting the timeout to " + std::to_string(timeout_s) +
              " s failed: " + std::strerror(errno);
      close_disarmed();
      return false;
    }
    actual_timeout_s = t;
    if (t != timeout_s) {
      error = path + ": the driver took a timeout of " + std::to_string(t) + " s, not the " +
              std::to_string(timeout_s) + " s asked for";
      close_disarmed();
      return false;
    }
    return keepalive();
  }
  bool keepalive() override { return fd_ >= 0 && ::ioctl(fd_, WDIOC_KEEPALIVE, 0) == 0; }
  void close_disarmed() override {
    if (fd_ < 0) return;
    const char v = 'V';
    (void)!::write(fd_, &v, 1);
    ::close(fd_);
    fd_ = -1;
  }

 private:
  int fd_ = -1;
};

}  // namespace

std::unique_ptr<KernelWatchdog> make_linux_watchdog() {
  return std::make_unique<LinuxWatchdog>();
}

DeviceWatchdog::DeviceWatchdog(std::unique_ptr<KernelWatchdog> device, std::string path,
                               int timeout_s, const std::atomic<std::uint64_t>& ticks,
                               const Watchdog& watchdog)
    : device_(std::move(device)),
      path_(std::move(path)),
      timeout_s_(timeout_s),
      ticks_(ticks),
      watchdog_(watchdog) {}

DeviceWatchdog::~DeviceWatchdog() {
  stop();
}

bool DeviceWatchdog::start(std::string& error) {
  if (thread_.joinable()) return true;
  if (!device_->open(path_, timeout_s_, stats_.timeout_s, stats_.identity, stats_.magic_close,
                     error)) {
    return false;
  }
  stats_.opened = true;
  feeds_.store(1);  // open() fed once
  stop_.store(false);
  thread_ = std::thread([this] { run(); });
  return true;
}

void DeviceWatchdog::run() {
  using clock = std::chrono::steady_clock;
  const auto every = std::chrono::milliseconds(std::int64_t{timeout_s_} * 1000 / 4);
  std::uint64_t last = ticks_.load(std::memory_order_relaxed);
  auto next = clock::now() + every;
  while (!stop_.load()) {
    // Short sleeps so stop() is quick; the feed itself happens on `next` only.
    std::this_thread::sleep_until(std::min(next, clock::now() + std::chrono::milliseconds(20)));
    if (clock::now() < next) continue;
    next += every;
    const std::uint64_t now = ticks_.load(std::memory_order_relaxed);
    const WatchdogPhase phase = watchdog_.phase();
    const bool healthy = !watchdog_.tripped() &&
                         (phase == WatchdogPhase::loop ? now != last
                                                       : phase == WatchdogPhase::startup ||
                                                             phase == WatchdogPhase::shutdown);
    last = now;
    if (healthy && device_->keepalive()) {
      feeds_.fetch_add(1);
    } else {
      withheld_.fetch_add(1);
    }
  }
}

void DeviceWatchdog::stop() {
  if (!thread_.joinable()) return;
  stop_.store(true);
  thread_.join();
  device_->close_disarmed();
}

DeviceWatchdogStats DeviceWatchdog::stats() const {
  DeviceWatchdogStats s = stats_;
  s.feeds = feeds_.load();
  s.withheld = withheld_.load();
  return s;
}

}  // namespace tandem::app
