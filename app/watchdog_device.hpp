#pragma once
// The Linux watchdog device (watchdog(4): /dev/watchdog, a hardware timer or `softdog`): the
// kernel resets the machine unless the device is fed within its timeout. It is the layer below
// the in-process watchdog and systemd's: it catches what takes the whole process (SIGKILL, OOM,
// SIGSTOP, a hung kernel thread) and the service manager with it. Fed from its own thread, and
// only while the in-process watchdog has not tripped and, in the loop, the tick counter moved
// since the last feed (start-up and shutdown are fed within the in-process watchdog's budgets
// for them). Closed with the magic 'V' at an orderly exit, so a clean stop does not reset the
// machine; any other exit leaves the timer running.
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "app/watchdog.hpp"

namespace tandem::app {

// The device calls, behind a seam so the feeding policy is tested without a kernel timer.
class KernelWatchdog {
 public:
  virtual ~KernelWatchdog() = default;
  // Opens (which starts the timer), sets the timeout and reads back what the driver took.
  virtual bool open(const std::string& path, int timeout_s, int& actual_timeout_s,
                    std::string& identity, bool& magic_close, std::string& error) = 0;
  virtual bool keepalive() = 0;
  virtual void close_disarmed() = 0;  // magic close: stops the timer (unless nowayout)
};
std::unique_ptr<KernelWatchdog> make_linux_watchdog();

struct DeviceWatchdogStats {
  bool opened = false;
  int timeout_s = 0;           // as the driver reports it
  std::string identity;        // watchdog_info.identity, e.g. "Software Watchdog"
  bool magic_close = false;    // false: the machine resets timeout_s after any exit
  std::uint64_t feeds = 0;     // keepalives that went through
  std::uint64_t withheld = 0;  // feed times at which the loop was not healthy
};

class DeviceWatchdog {
 public:
  // `watchdog`: the in-process one, whose phase and trip decide (it must outlive this).
  DeviceWatchdog(std::unique_ptr<KernelWatchdog> device, std::string path, int timeout_s,
                 const std::atomic<std::uint64_t>& ticks, const Watchdog& watchdog);
  ~DeviceWatchdog();
  DeviceWatchdog(const DeviceWatchdog&) = delete;
  DeviceWatchdog& operator=(const DeviceWatchdog&) = delete;

  // Opens the device (the timer runs from here) and starts feeding every timeout / 4. Error names
  // the device and what it lacks.
  bool start(std::string& error);
  // Orderly end: stops feeding and disarms the device.
  void stop();
  DeviceWatchdogStats stats() const;

 private:
  void run();

  std::unique_ptr<KernelWatchdog> device_;
  std::string path_;
  int timeout_s_;
  const std::atomic<std::uint64_t>& ticks_;
  const Watchdog& watchdog_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  DeviceWatchdogStats stats_;
  std::atomic<std::uint64_t> feeds_{0}, withheld_{0};
};

}  // namespace tandem::app
