#include <gtest/gtest.h>

#include <cstdint>
#include <thread>

#include "hal/spsc_ring.hpp"

using tandem::hal::SpscRing;

TEST(SpscRing, FifoAndFull) {
  SpscRing<int> r(4);
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(r.try_push(i));
  EXPECT_FALSE(r.try_push(99));
  EXPECT_EQ(r.size(), 4u);
  int v = -1;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(r.try_pop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(r.try_pop(v));
  EXPECT_TRUE(r.try_push(5));  // wraps around
  ASSERT_TRUE(r.try_pop(v));
  EXPECT_EQ(v, 5);
}

TEST(SpscRing, TwoThreadsSeeEveryValueInOrder) {
  SpscRing<std::uint64_t> r(64);
  constexpr std::uint64_t kN = 200'000;
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kN; ++i) {
      while (!r.try_push(i)) std::this_thread::yield();
    }
  });
  std::uint64_t expected = 0;
  std::uint64_t v = 0;
  while (expected < kN) {
    if (r.try_pop(v)) {
      ASSERT_EQ(v, expected);
      ++expected;
    }
  }
  producer.join();
  EXPECT_EQ(r.size(), 0u);
}
