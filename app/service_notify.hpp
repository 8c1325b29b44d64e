#pragma once
// systemd's service protocol (sd_notify(3), without libsystemd): READY=1 once the loop runs,
// WATCHDOG=1 every half WatchdogSec while the loop is healthy (its tick counter moved since the
// last ping and the in-process watchdog has not tripped), STOPPING=1 at the end. Does nothing
// when the process was not started by systemd (no NOTIFY_SOCKET). Its own thread, never the
// loop's; the loop only ever increments its tick counter.
#include <atomic>
#include <cstdint>
#include <string>
#include <thread>

namespace tandem::app {

// One datagram to $NOTIFY_SOCKET ("@name" = abstract socket). False when not set or not sent.
bool notify_systemd(const std::string& message);

class ServiceNotifier {
 public:
  ServiceNotifier(const std::atomic<std::uint64_t>& ticks,
                  const std::atomic<bool>* watchdog_tripped)
      : ticks_(ticks), tripped_(watchdog_tripped) {}
  ~ServiceNotifier() { stop(); }
  // Starts the thread when systemd asked for notifications; returns whether it did.
  bool start();
  void stop();  // sends STOPPING=1; idempotent
  std::uint64_t pings() const { return pings_.load(); }

 private:
  const std::atomic<std::uint64_t>& ticks_;
  const std::atomic<bool>* tripped_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> pings_{0};
};

}  // namespace tandem::app
