// The cyclic path (master read/write, drive emulators, sim bus) allocates nothing, and what a
// tick of the master costs. The counting allocator is tests/support/alloc_counter.hpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "canopen_world.hpp"
#include "support/alloc_counter.hpp"

namespace {
std::vector<int>* volatile g_escape = nullptr;  // keeps the probe allocation from being elided
}  // namespace

namespace tandem::sim {
namespace {

using namespace canopen_world;  // NOLINT: the shared test world

TEST(CanopenNoAlloc, CounterSeesAnAllocation) {
  long seen = 0;
  {
    tandem::testing::CountAllocations counter;
    g_escape = new std::vector<int>(100);
    seen = counter.count();
  }
  delete g_escape;
  EXPECT_GE(seen, 1);
}

TEST(CanopenNoAlloc, CyclicPathDoesNotAllocateEvenUnderFaults) {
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
  tandem::testing::CountAllocations counter;
  for (int k = 0; k < 2000; ++k) {
    const auto req = (k / 400) % 2 == 0 ? hal::DriveRequest::enable : hal::DriveRequest::quick_stop;
    w.tick(command(req, {1, -1, 2, -2}));
    if (k == 1000) w.drive(1).inject_fault(canopen::kEmcyOverVoltage);
    if (k == 1100) w.drive(1).clear_fault_cause();
  }
  tandem::testing::count_allocations_on_this_thread(false);
  EXPECT_EQ(counter.count(), 0);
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
