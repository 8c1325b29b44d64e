#include <gtest/gtest.h>

#include <memory>

#include "app/histogram.hpp"

using tandem::app::Histogram;

TEST(Histogram, EmptyIsZero) {
  Histogram h;
  EXPECT_EQ(h.count(), 0u);
  EXPECT_EQ(h.quantile_us(0.5), 0.0);
  EXPECT_EQ(h.max_ns(), 0);
}

TEST(Histogram, QuantilesOfUniformMicroseconds) {
  auto h = std::make_unique<Histogram>();
  for (int us = 0; us < 1000; ++us) h->record_ns(us * 1000 + 500);  // 0.5, 1.5, ... 999.5 us
  EXPECT_EQ(h->count(), 1000u);
  EXPECT_DOUBLE_EQ(h->quantile_us(0.5), 500.0);   // 500th sample lives in bin [499, 500)
  EXPECT_DOUBLE_EQ(h->quantile_us(0.99), 990.0);
  EXPECT_EQ(h->min_ns(), 500);
  EXPECT_EQ(h->max_ns(), 999'500);
  const auto s = tandem::app::summarize(*h);
  EXPECT_DOUBLE_EQ(s.max_us, 999.5);
  EXPECT_DOUBLE_EQ(s.min_us, 0.5);
}

TEST(Histogram, OverflowKeepsExactMax) {
  auto h = std::make_unique<Histogram>();
  for (int i = 0; i < 98; ++i) h->record_ns(10'000);
  h->record_ns(50'000'000);  // 50 ms: beyond the bins
  h->record_ns(70'000'000);
  EXPECT_EQ(h->overflow(), 2u);
  EXPECT_DOUBLE_EQ(h->quantile_us(0.99), 70'000.0);
  EXPECT_DOUBLE_EQ(h->quantile_us(0.5), 11.0);
  EXPECT_EQ(h->max_ns(), 70'000'000);
}

TEST(Histogram, NegativeIsClampedAndResetClears) {
  auto h = std::make_unique<Histogram>();
  h->record_ns(-5);
  EXPECT_EQ(h->min_ns(), 0);
  h->reset();
  EXPECT_EQ(h->count(), 0u);
}

TEST(Histogram, MedianNeverExceedsMax) {
  auto h = std::make_unique<Histogram>();
  h->record_ns(200);  // 0.2 us: bin edge 1 us but max is 0.2 us
  EXPECT_DOUBLE_EQ(h->quantile_us(0.5), 0.2);
}
