#include "estimator/window.hpp"

#include <gtest/gtest.h>

namespace tandem::est {
namespace {

Sample numbered(int i) {
  Sample s{};
  for (int c = 0; c < kChannels; ++c) s[static_cast<std::size_t>(c)] = static_cast<float>(i * 10 + c);
  return s;
}

TEST(Window, CountsUntilFullThenSaturates) {
  Window w;
  EXPECT_EQ(w.count(), 0);
  EXPECT_FALSE(w.full());
  for (int i = 0; i < kWindow - 1; ++i) w.push(numbered(i));
  EXPECT_EQ(w.count(), kWindow - 1);
  EXPECT_FALSE(w.full());
  w.push(numbered(kWindow - 1));
  EXPECT_TRUE(w.full());
  for (int i = 0; i < 1000; ++i) w.push(numbered(i));
  EXPECT_EQ(w.count(), kWindow);
}

TEST(Window, PositionZeroIsOldestAcrossManyWraps) {
  Window w;
  for (int n = 0; n < 3 * kWindow + 17; ++n) {
    w.push(numbered(n));
    if (!w.full()) continue;
    const int oldest = n - (kWindow - 1);
    for (int k : {0, 1, 73, kWindow - 2, kWindow - 1})
      for (int c = 0; c < kChannels; ++c)
        ASSERT_EQ(w.at(k)[c], numbered(oldest + k)[static_cast<std::size_t>(c)]) << "n=" << n << " k=" << k;
    ASSERT_EQ(w.newest()[0], numbered(n)[0]);
  }
}

TEST(Window, DataIsTheNetworkInputInPositionMajorOrder) {
  Window w;
  for (int n = 0; n < kWindow + 40; ++n) w.push(numbered(n));
  const float* d = w.data();
  for (int k = 0; k < kWindow; ++k)
    for (int c = 0; c < kChannels; ++c)
      ASSERT_EQ(d[k * kChannels + c], numbered(40 + k)[static_cast<std::size_t>(c)]);
}

TEST(Window, PartialFillKeepsNewestAtTheEnd) {
  Window w;
  for (int n = 0; n < 5; ++n) w.push(numbered(n));
  EXPECT_EQ(w.count(), 5);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(w.at(kWindow - 5 + i)[0], numbered(i)[0]);
}

TEST(Window, ResetStartsCountingAgain) {
  Window w;
  for (int n = 0; n < kWindow + 3; ++n) w.push(numbered(n));
  w.reset();
  EXPECT_EQ(w.count(), 0);
  for (int n = 0; n < kWindow; ++n) w.push(numbered(500 + n));
  EXPECT_TRUE(w.full());
  EXPECT_EQ(w.at(0)[0], numbered(500)[0]);
  EXPECT_EQ(w.newest()[0], numbered(500 + kWindow - 1)[0]);
}

}  // namespace
}  // namespace tandem::est
