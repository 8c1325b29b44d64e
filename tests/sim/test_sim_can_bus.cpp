#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <thread>
#include <vector>

#include "hal/sim/sim_can_bus.hpp"
#include "hal/sim/sim_clock.hpp"
#include "support/alloc_counter.hpp"

namespace tandem::sim {
namespace {

hal::CanFrame frame(std::uint32_t id, std::uint8_t b0, std::uint8_t len = 1) {
  hal::CanFrame f;
  f.id = id;
  f.len = len;
  for (int i = 0; i < 8; ++i) f.data[i] = b0;
  return f;
}

std::vector<hal::CanFrame> drain(hal::CanBus& bus) {
  std::vector<hal::CanFrame> out;
  hal::CanFrame f;
  while (bus.receive(f)) out.push_back(f);
  return out;
}

TEST(SimCanBus, DeliversToEveryOtherEndpointAfterLatency) {
  SimClock clock(100'000);
  SimCanBusConfig cfg;
  cfg.latency_ns = 250'000;
  SimCanBus bus(clock, cfg);
  auto* a = bus.add_endpoint();
  auto* b = bus.add_endpoint();
  auto* c = bus.add_endpoint();
  ASSERT_NE(c, nullptr);
  ASSERT_EQ(a->send(frame(0x181, 7)), hal::SendResult::sent);
  clock.sleep_until_ns(200'000);
  EXPECT_TRUE(drain(*b).empty());  // not yet due
  clock.sleep_until_ns(250'000);
  const auto rb = drain(*b);
  ASSERT_EQ(rb.size(), 1U);
  EXPECT_EQ(rb[0].id, 0x181U);
  EXPECT_EQ(rb[0].data[0], 7);
  EXPECT_EQ(rb[0].stamp_ns, 250'000);
  EXPECT_EQ(drain(*c).size(), 1U);
  EXPECT_TRUE(drain(*a).empty());  // never to the sender
  EXPECT_EQ(a->counters().tx_frames, 1U);
  EXPECT_EQ(b->counters().rx_frames, 1U);
}

TEST(SimCanBus, OrderedBySendTimeThenSequence) {
  SimClock clock(1'000);
  SimCanBus bus(clock, {});
  auto* a = bus.add_endpoint();
  auto* b = bus.add_endpoint();
  auto* c = bus.add_endpoint();
  a->send(frame(0x201, 1));
  b->send(frame(0x202, 2));
  clock.sleep_until_ns(10'000);
  a->send(frame(0x203, 3));
  b->send(frame(0x204, 4));
  a->send(frame(0x205, 5));
  clock.sleep_until_ns(1'000'000);
  const auto rc = drain(*c);
  ASSERT_EQ(rc.size(), 5U);
  for (std::size_t i = 0; i < rc.size(); ++i) EXPECT_EQ(rc[i].data[0], i + 1);
  EXPECT_LE(rc[0].stamp_ns, rc[2].stamp_ns);
}

TEST(SimCanBus, BoundedQueuesReportFullAndOverflow) {
  SimClock clock(1'000);
  SimCanBusConfig cfg;
  cfg.tx_capacity = 4;
  cfg.rx_capacity = 6;
  cfg.latency_ns = 1'000'000;
  SimCanBus bus(clock, cfg);
  auto* a = bus.add_endpoint();
  auto* b = bus.add_endpoint();
  for (int i = 0; i < 4; ++i) EXPECT_EQ(a->send(frame(0x100, 0)), hal::SendResult::sent);
  EXPECT_EQ(a->send(frame(0x100, 0)), hal::SendResult::queue_full);
  EXPECT_EQ(a->counters().tx_queue_full, 1U);
  clock.sleep_until_ns(1'000'000);  // the four are delivered, the wire is free again
  for (int i = 0; i < 4; ++i) EXPECT_EQ(a->send(frame(0x100, 0)), hal::SendResult::sent);
  clock.sleep_until_ns(2'000'000);
  EXPECT_EQ(drain(*b).size(), 6U);
  EXPECT_EQ(b->counters().rx_dropped, 2U);
}

TEST(SimCanBus, BusOffEndpointNeitherSendsNorReceives) {
  SimClock clock(1'000);
  SimCanBus bus(clock, {});
  auto* a = bus.add_endpoint();
  auto* b = bus.add_endpoint();
  bus.set_bus_off(1, true);
  EXPECT_EQ(b->state(), hal::BusState::bus_off);
  EXPECT_EQ(b->send(frame(0x100, 0)), hal::SendResult::bus_off);
  a->send(frame(0x100, 0));
  clock.sleep_until_ns(1'000'000);
  EXPECT_TRUE(drain(*b).empty());
  bus.set_bus_off(1, false);
  EXPECT_EQ(b->state(), hal::BusState::error_active);
  a->send(frame(0x100, 0));
  clock.sleep_until_ns(2'000'000);
  EXPECT_EQ(drain(*b).size(), 1U);
}

TEST(SimCanBus, DropEveryNthOnlyMatchingIds) {
  SimClock clock(1'000);
  SimCanBus bus(clock, {});
  auto* a = bus.add_endpoint();
  auto* b = bus.add_endpoint();
  bus.set_drop({{0x180, 0x1FF}, 3, 0.0});
  for (int i = 0; i < 9; ++i) {
    a->send(frame(0x181, static_cast<std::uint8_t>(i)));
    a->send(frame(0x701, static_cast<std::uint8_t>(i)));
  }
  clock.sleep_until_ns(1'000'000);
  const auto rb = drain(*b);
  int tpdo = 0;
  int hb = 0;
  for (const auto& f : rb) {
    if (f.id == 0x181) {
      ++tpdo;
      EXPECT_NE(f.data[0] % 3, 2);  // the 3rd, 6th, 9th (payload 2, 5, 8) are gone
    } else {
      ++hb;
    }
  }
  EXPECT_EQ(tpdo, 6);
  EXPECT_EQ(hb, 9);
  EXPECT_EQ(bus.stats().dropped_by_fault, 3U);
}

// Sends a fixed pattern under seeded drop + corrupt + flood and returns what one endpoint saw.
std::vector<hal::CanFrame> faulty_run(std::uint64_t seed) {
  SimClock clock(100'000);
  SimCanBusConfig cfg;
  cfg.seed = seed;
  SimCanBus bus(clock, cfg);
  auto* a = bus.add_endpoint();
  auto* b = bus.add_endpoint();
  bus.set_drop({{}, 0, 0.2});
  bus.set_corrupt({{0x200, 0x2FF}, 0, 0.3});
  FloodFault fl;
  fl.ids = {0x7E5, 0x000};
  fl.id_count = 2;
  fl.period_ns = 700'000;
  fl.start_ns = 1'000'000;
  fl.stop_ns = 20'000'000;
  bus.set_flood(fl);
  std::vector<hal::CanFrame> seen;
  for (int t = 1; t <= 40; ++t) {
    a->send(frame(0x201, static_cast<std::uint8_t>(t), 6));
    a->send(frame(0x080, 0, 0));
    clock.sleep_until_ns(t * 1'000'000LL);
    for (const auto& f : drain(*b)) seen.push_back(f);
  }
  return seen;
}

bool same(const std::vector<hal::CanFrame>& x, const std::vector<hal::CanFrame>& y) {
  if (x.size() != y.size()) return false;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (x[i].id != y[i].id || x[i].len != y[i].len || x[i].stamp_ns != y[i].stamp_ns) return false;
    for (int k = 0; k < 8; ++k) {
      if (x[i].data[k] != y[i].data[k]) return false;
    }
  }
  return true;
}

TEST(SimCanBus, SeededFaultsAreDeterministic) {
  const auto r1 = faulty_run(42);
  const auto r2 = faulty_run(42);
  const auto r3 = faulty_run(43);
  EXPECT_TRUE(same(r1, r2));
  EXPECT_FALSE(same(r1, r3));
  int flood = 0;
  int corrupted = 0;
  int rpdo = 0;
  for (const auto& f : r1) {
    if (f.id == 0x7E5 || f.id == 0x000) ++flood;
    if (f.id == 0x201) {
      ++rpdo;
      for (int k = 0; k < 6; ++k) corrupted += f.data[k] != f.data[(k + 1) % 6] ? 1 : 0;
    }
  }
  // Flood: one frame every 0.7 ms in [1 ms, 20 ms) = 28 frames, minus ~20 % dropped.
  EXPECT_GT(flood, 15);
  EXPECT_LE(flood, 28);
  EXPECT_GT(rpdo, 20);  // ~80 % of 40
  EXPECT_LT(rpdo, 40);
  EXPECT_GT(corrupted, 0);
  // Delivery is still ordered by time.
  for (std::size_t i = 1; i < r1.size(); ++i) EXPECT_LE(r1[i - 1].stamp_ns, r1[i].stamp_ns);
}

TEST(SimCanBus, CorruptFlipsExactlyOneByte) {
  SimClock clock(1'000);
  SimCanBus bus(clock, {});
  auto* a = bus.add_endpoint();
  auto* b = bus.add_endpoint();
  bus.set_corrupt({{}, 1, 0.0});  // every frame
  for (int i = 0; i < 50; ++i) a->send(frame(0x181, 0x55, 8));
  clock.sleep_until_ns(1'000'000);
  const auto rb = drain(*b);
  ASSERT_EQ(rb.size(), 50U);
  for (const auto& f : rb) {
    int diff = 0;
    for (int k = 0; k < 8; ++k) diff += f.data[k] != 0x55 ? 1 : 0;
    EXPECT_EQ(diff, 1);
  }
  EXPECT_EQ(bus.stats().corrupted, 50U);
}

// The injection port: another thread posts frames as sent by endpoint a; the simulation
// thread only advances time and reads its queues, and every frame reaches b and c, in order,
// never a, with no allocation on either thread.
TEST(SimCanBus, InjectedFramesFromAnotherThreadArriveInOrderWithoutAllocating) {
  SimClock clock(100'000);
  SimCanBusConfig cfg;
  cfg.inject_capacity = 8;
  SimCanBus bus(clock, cfg);
  auto* a = bus.add_endpoint();
  auto* b = bus.add_endpoint();
  auto* c = bus.add_endpoint();
  SimCanBus::InjectionPort* port = bus.make_injection_port(0);
  ASSERT_NE(port, nullptr);
  EXPECT_EQ(bus.make_injection_port(1), nullptr);  // one producer only
  constexpr std::uint32_t kN = 5'000;
  long producer_allocations = -1;
  std::uint64_t producer_full = 0;
  std::thread producer([&] {
    tandem::testing::count_allocations_on_this_thread(true);
    const long before = tandem::testing::allocations();
    for (std::uint32_t i = 0; i < kN; ++i) {
      hal::CanFrame f = frame(0x200 + (i % 16), 0, 4);
      f.data[0] = static_cast<std::uint8_t>(i);
      f.data[1] = static_cast<std::uint8_t>(i >> 8U);
      while (port->send(f) != hal::SendResult::sent) {
        ++producer_full;
        std::this_thread::yield();
      }
    }
    producer_allocations = tandem::testing::allocations() - before;
    tandem::testing::count_allocations_on_this_thread(false);
  });
  std::uint32_t next_b = 0;
  std::uint32_t next_c = 0;
  bool in_order = true;
  bool a_got_one = false;
  std::int64_t last_stamp = 0;
  long consumer_allocations = 0;
  {
    tandem::testing::CountAllocations counting;
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    hal::CanFrame f;
    while ((next_b < kN || next_c < kN) && std::chrono::steady_clock::now() < give_up) {
      clock.sleep_until_ns(clock.now_ns() + 100'000);
      while (b->receive(f)) {
        const std::uint32_t seq = f.data[0] | (static_cast<std::uint32_t>(f.data[1]) << 8U);
        in_order = in_order && seq == next_b && f.id == 0x200 + (seq % 16) &&
                   f.stamp_ns >= last_stamp;
        last_stamp = f.stamp_ns;
        ++next_b;
      }
      while (c->receive(f)) {
        const std::uint32_t seq = f.data[0] | (static_cast<std::uint32_t>(f.data[1]) << 8U);
        in_order = in_order && seq == next_c;
        ++next_c;
      }
      a_got_one = a_got_one || a->receive(f);
    }
    consumer_allocations = counting.count();
  }
  producer.join();
  EXPECT_EQ(next_b, kN);
  EXPECT_EQ(next_c, kN);
  EXPECT_TRUE(in_order);
  EXPECT_FALSE(a_got_one);
  EXPECT_EQ(bus.posted(), kN);
  EXPECT_EQ(bus.post_rejected(), producer_full);
  EXPECT_EQ(bus.stats().injected, kN);
  EXPECT_EQ(a->counters().tx_frames, kN);  // counted as a's frames on the wire
  EXPECT_EQ(port->counters().tx_frames, kN);
  EXPECT_EQ(producer_allocations, 0);
  EXPECT_EQ(consumer_allocations, 0);
}

// Bounded: the ring (rounded up to a power of two) refuses posts when full, and taken frames
// have their own in-flight budget of the same size. Posted frames wait in the ring until
// something observes simulated time; their send time is the moment they are taken.
TEST(SimCanBus, InjectionRingIsBoundedAndTakenWhenTimeIsObserved) {
  SimClock clock(1'000);
  SimCanBusConfig cfg;
  cfg.inject_capacity = 3;  // -> 4
  cfg.latency_ns = 50'000;
  SimCanBus bus(clock, cfg);
  auto* a = bus.add_endpoint();
  auto* b = bus.add_endpoint();
  EXPECT_EQ(bus.config().inject_capacity, 4U);
  SimCanBus::InjectionPort* port = bus.make_injection_port(0);
  ASSERT_NE(port, nullptr);
  for (std::uint8_t i = 0; i < 4; ++i) EXPECT_EQ(port->send(frame(0x080, i)), hal::SendResult::sent);
  EXPECT_EQ(port->send(frame(0x080, 9)), hal::SendResult::queue_full);
  EXPECT_EQ(bus.post_rejected(), 1U);
  EXPECT_EQ(port->counters().tx_queue_full, 1U);
  EXPECT_EQ(bus.stats().injected, 0U);  // nobody observed time yet
  clock.sleep_until_ns(10'000);
  bus.pump();  // taken at 10 us: the four go on the wire, the ring is free
  EXPECT_EQ(bus.stats().injected, 4U);
  for (std::uint8_t i = 4; i < 8; ++i) EXPECT_EQ(port->send(frame(0x080, i)), hal::SendResult::sent);
  bus.pump();  // the in-flight budget is spent: these four stay in the ring
  EXPECT_EQ(bus.stats().injected, 4U);
  EXPECT_EQ(port->send(frame(0x080, 9)), hal::SendResult::queue_full);
  clock.sleep_until_ns(60'000);
  hal::CanFrame f;
  for (std::uint8_t i = 0; i < 4; ++i) {
    ASSERT_TRUE(b->receive(f));
    EXPECT_EQ(f.data[0], i);
    EXPECT_EQ(f.stamp_ns, 60'000);  // taken at 10 us + 50 us latency
  }
  // That receive() delivered the first four and took the next four at 60 us.
  EXPECT_EQ(bus.stats().injected, 8U);
  EXPECT_FALSE(b->receive(f));
  clock.sleep_until_ns(110'000);
  for (std::uint8_t i = 4; i < 8; ++i) {
    ASSERT_TRUE(b->receive(f));
    EXPECT_EQ(f.data[0], i);
    EXPECT_EQ(f.stamp_ns, 110'000);
  }
  // A bus-off sender gets nothing out, injected or not.
  bus.set_bus_off(0, true);
  EXPECT_EQ(port->send(frame(0x080, 20)), hal::SendResult::sent);
  clock.sleep_until_ns(200'000);
  EXPECT_FALSE(b->receive(f));
  EXPECT_EQ(bus.stats().injected, 9U);
  EXPECT_EQ(a->counters().tx_frames, 8U);
}

}  // namespace
}  // namespace tandem::sim
