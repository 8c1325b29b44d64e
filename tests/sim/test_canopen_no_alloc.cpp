// The cyclic path (master read/write, drive emulators, sim bus) allocates nothing, and what a
// tick of the master costs. Global operator new is replaced in this executable only.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <vector>

#include "canopen_world.hpp"

// The replaced operators pair malloc with free; GCC's inliner cannot see that and warns.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

namespace {
std::atomic<bool> g_armed{false};
std::atomic<long> g_allocations{0};
std::vector<int>* volatile g_escape = nullptr;  // keeps the probe allocation from being elided
}  // namespace

void* operator new(std::size_t n) {
  if (g_armed.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}

namespace tandem::sim {
namespace {

using namespace canopen_world;  // NOLINT: the shared test world

TEST(CanopenNoAlloc, CounterSeesAnAllocation) {
  g_armed = true;
  g_escape = new std::vector<int>(100);
  g_armed = false;
  delete g_escape;
  EXPECT_GE(g_allocations.exchange(0), 1);
}

TEST(CanopenNoAlloc, CyclicPathDoesNotAllocateEvenUnderFaults) {
  g_allocations = 0;
  World w;
  w.start();
  w.run(command(hal::DriveRequest::enable, {1, 2, 3, 4}), 20);
  w.bus.set_drop({{0x180, 0x2FF}, 0, 0.02});
  w.bus.set_corrupt({{0x700, 0x7FF}, 0, 0.02});
  FloodFault fl;
  fl.ids = {0x7E5, 0x181};
  fl.id_count = 2;
  fl.len = 3;
  fl.period_ns = 700'000;
  w.bus.set_flood(fl);
  g_armed = true;
  for (int k = 0; k < 2000; ++k) {
    const auto req = (k / 400) % 2 == 0 ? hal::DriveRequest::enable : hal::DriveRequest::quick_stop;
    w.tick(command(req, {1, -1, 2, -2}));
    if (k == 1000) w.drive(1).inject_fault(canopen::kEmcyOverVoltage);
    if (k == 1100) w.drive(1).clear_fault_cause();
  }
  g_armed = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_GT(w.base->counters().malformed, 0U);  // the flood's short 0x181 frames
}

TEST(CanopenNoAlloc, MasterReadWriteCost) {
  World w;
  w.start();
  std::vector<double> us;
  us.reserve(4000);
  for (int k = 0; k < 4000; ++k) {
    w.t += kTick;
    w.clock.sleep_until_ns(w.t);
    const auto t0 = std::chrono::steady_clock::now();
    w.base->read(w.state);
    w.base->write(command(hal::DriveRequest::enable, {1, 1, 1, 1}));
    const auto t1 = std::chrono::steady_clock::now();
    us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
  }
  std::sort(us.begin(), us.end());
  const double median = us[us.size() / 2];
  const double p99 = us[us.size() * 99 / 100];
  std::printf(
      "master read()+write(), 4 drives on SimCanBus: median %.2f us, p99 %.2f us, max %.2f us\n",
      median, p99, us.back());
  RecordProperty("median_us", std::to_string(median));
  EXPECT_LT(median, 1000.0);  // a generous bound: a 5 ms tick must never be dominated by this
}

}  // namespace
}  // namespace tandem::sim
