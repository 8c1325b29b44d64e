#include "app/histogram.hpp"

#include <cmath>

namespace tandem::app {

void Histogram::record_ns(std::int64_t ns) {
  if (ns < 0) ns = 0;  // a clock read just before the deadline; treat as on time
  const std::int64_t bin = ns / 1000;
  bins_[static_cast<std::size_t>(bin < kBins ? bin : kBins)] += 1;
  if (count_ == 0 || ns < min_ns_) min_ns_ = ns;
  if (count_ == 0 || ns > max_ns_) max_ns_ = ns;
  ++count_;
}

void Histogram::reset() { *this = Histogram(); }

double Histogram::quantile_us(double q) const {
  if (count_ == 0) return 0.0;
  if (q <= 0.0) return static_cast<double>(min_ns_) / 1000.0;
  if (q >= 1.0) return static_cast<double>(max_ns_) / 1000.0;
  // Rank of the sample that the quantile names (nearest-rank definition).
  const auto rank = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count_)));
  std::uint64_t seen = 0;
  for (int i = 0; i < kBins; ++i) {
    seen += bins_[static_cast<std::size_t>(i)];
    if (seen >= rank) {
      const double edge = static_cast<double>(i + 1);
      const double max_us = static_cast<double>(max_ns_) / 1000.0;
      return edge < max_us ? edge : max_us;  // never report more than was seen
    }
  }
  return static_cast<double>(max_ns_) / 1000.0;
}

TimingSummary summarize(const Histogram& h) {
  return {static_cast<double>(h.min_ns()) / 1000.0, h.quantile_us(0.5), h.quantile_us(0.99),
          static_cast<double>(h.max_ns()) / 1000.0};
}

}  // namespace tandem::app
