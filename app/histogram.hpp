#pragma once
#include <array>
#include <cstdint>

namespace tandem::app {

// Fixed-size latency histogram: 1 us bins up to kBins us, one overflow bin, exact min/max.
// record() is O(1), allocation-free and lock-free (single writer), so the loop can call it.
class Histogram {
 public:
  static constexpr int kBins = 20'000;  // 20 ms at 1 us resolution; beyond that, overflow

  void record_ns(std::int64_t ns);
  void reset();

  std::uint64_t count() const { return count_; }
  std::uint64_t overflow() const { return bins_[kBins]; }
  std::int64_t min_ns() const { return count_ ? min_ns_ : 0; }
  std::int64_t max_ns() const { return count_ ? max_ns_ : 0; }
  // Upper edge of the bin holding quantile q (0..1), in microseconds; the exact max when the
  // quantile falls in the overflow bin. 0 when empty.
  double quantile_us(double q) const;

 private:
  std::array<std::uint32_t, kBins + 1> bins_{};
  std::uint64_t count_ = 0;
  std::int64_t min_ns_ = 0;
  std::int64_t max_ns_ = 0;
};

struct TimingSummary {
  double min_us = 0, median_us = 0, p99_us = 0, max_us = 0;
};
TimingSummary summarize(const Histogram& h);

}  // namespace tandem::app
