#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <thread>

#include "app/posix_clock.hpp"
#include "app/watchdog_device.hpp"

using namespace tandem::app;

namespace {

struct FakeDevice final : KernelWatchdog {
  struct Log {
    std::atomic<int> keepalives{0};
    std::atomic<bool> open{false}, disarmed{false};
  };
  explicit FakeDevice(Log& log, bool fail_open = false) : log_(log), fail_open_(fail_open) {}
  bool open(const std::string& path, int timeout_s, int& actual, std::string& identity,
            bool& magic_close, std::string& error) override {
    if (fail_open_) {
      error = path + ": no such device";
      return false;
    }
    log_.open = true;
    actual = timeout_s;
    identity = "fake";
    magic_close = true;
    return keepalive();
  }
  bool keepalive() override {
    ++log_.keepalives;
    return true;
  }
  void close_disarmed() override { log_.disarmed = true; }
  Log& log_;
  bool fail_open_;
};

struct NoStop final : EmergencyStop {
  int engage() override { return 0; }
};

// The in-process watchdog the device listens to, with a loop the test ticks by hand.
struct Rig {
  Rig() : dog(last_end, clock, timeouts(), 1'000'000, &estop) {}
  static WatchdogTimeouts timeouts() {
    WatchdogTimeouts t;
    t.loop_ns = 200'000'000;
    return t;
  }
  // 5 ms ticks for `ms` milliseconds.
  void tick_for(int ms) {
    for (int i = 0; i < ms / 5; ++i) {
      ticks.fetch_add(1);
      last_end.store(clock.now_ns());
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  PosixClock clock;
  std::atomic<std::uint64_t> ticks{0};
  std::atomic<std::int64_t> last_end{0};
  NoStop estop;
  Watchdog dog;
  FakeDevice::Log log;
};

}  // namespace

TEST(DeviceWatchdog, OpenFailureIsReportedAndNothingRuns) {
  Rig r;
  DeviceWatchdog d(std::make_unique<FakeDevice>(r.log, true), "/dev/watchdog", 1, r.ticks, r.dog);
  std::string error;
  EXPECT_FALSE(d.start(error));
  EXPECT_EQ(error, "/dev/watchdog: no such device");
  EXPECT_FALSE(d.stats().opened);
}

// Timeout 1 s: fed every 250 ms. Fed through start-up (the in-process watchdog's budget), fed
// while the loop ticks, withheld while it does not, disarmed at the orderly end.
TEST(DeviceWatchdog, FedOnlyWhileTheLoopIsHealthy) {
  Rig r;
  r.dog.start(WatchdogPhase::startup);
  DeviceWatchdog d(std::make_unique<FakeDevice>(r.log), "/dev/watchdog", 1, r.ticks, r.dog);
  std::string error;
  ASSERT_TRUE(d.start(error)) << error;
  EXPECT_EQ(r.log.keepalives.load(), 1);  // opening fed it
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  const int in_startup = r.log.keepalives.load();
  EXPECT_GE(in_startup, 2);  // no tick yet, but start-up is within its budget
  r.dog.enter(WatchdogPhase::loop);
  r.tick_for(800);
  const int in_loop = r.log.keepalives.load();
  EXPECT_GE(in_loop - in_startup, 2);
  EXPECT_EQ(d.stats().withheld, 0u);
  // The loop stalls: no tick since the last feed, no feed (and after 200 ms the in-process
  // watchdog trips as well).
  std::this_thread::sleep_for(std::chrono::milliseconds(60));
  const int before_stall = r.log.keepalives.load();
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  EXPECT_LE(r.log.keepalives.load() - before_stall, 1);  // at most the feed of ticks before it
  EXPECT_GE(d.stats().withheld, 1u);
  EXPECT_TRUE(r.dog.tripped());  // and the in-process one tripped meanwhile
  // Ticks again after a trip: still withheld (the trip latches; a restart is the way out).
  const int after_trip = r.log.keepalives.load();
  r.tick_for(600);
  EXPECT_EQ(r.log.keepalives.load(), after_trip);
  d.stop();
  EXPECT_TRUE(r.log.disarmed.load());
  r.dog.stop();
}

// An orderly shutdown is slower than the device's timeout but within the in-process budget:
// the machine is not reset under it.
TEST(DeviceWatchdog, FedThroughAnOrderlyShutdown) {
  Rig r;
  r.dog.start(WatchdogPhase::loop);
  DeviceWatchdog d(std::make_unique<FakeDevice>(r.log), "/dev/watchdog", 1, r.ticks, r.dog);
  std::string error;
  ASSERT_TRUE(d.start(error)) << error;
  r.tick_for(300);
  r.dog.enter(WatchdogPhase::shutdown);
  const int at_shutdown = r.log.keepalives.load();
  std::this_thread::sleep_for(std::chrono::milliseconds(800));
  EXPECT_GE(r.log.keepalives.load() - at_shutdown, 2);
  EXPECT_EQ(d.stats().withheld, 0u);
  d.stop();
  r.dog.stop();
}

// The real device calls against things that are not a watchdog: each error names the path and
// what was wrong, and nothing is left open.
TEST(LinuxWatchdog, ErrorsNameTheDeviceAndTheProblem) {
  auto w = make_linux_watchdog();
  int t = 0;
  std::string id, error;
  bool magic = false;
  EXPECT_FALSE(w->open("/nonexistent/watchdog", 5, t, id, magic, error));
  EXPECT_NE(error.find("/nonexistent/watchdog: No such file or directory"), std::string::npos)
      << error;
  EXPECT_NE(error.find("softdog"), std::string::npos) << error;
  char path[] = "/tmp/tandem_wd_XXXXXX";
  const int fd = mkstemp(path);
  ASSERT_GE(fd, 0);
  close(fd);
  EXPECT_FALSE(w->open(path, 5, t, id, magic, error));
  EXPECT_NE(error.find("not a character device"), std::string::npos) << error;
  std::remove(path);
  // A character device that is not a watchdog: the timeout cannot be set.
  EXPECT_FALSE(w->open("/dev/null", 5, t, id, magic, error));
  EXPECT_NE(error.find("/dev/null: setting the timeout to 5 s failed"), std::string::npos) << error;
  EXPECT_FALSE(w->keepalive());
}
