#pragma once
// tandem-drive-sim's lag measurement (a `drive-sim-lag` line at exit): how far behind its frames
// the process ran, and the CPU it took. No allocation after construction.
#include <sys/resource.h>

#include <array>
#include <cinttypes>
#include <cstdint>
#include <cstdio>

namespace tandem::drive_sim {

// How far behind the frames the process runs: receive time minus the frame's kernel stamp,
// per frame (1 ms bins up to 2 s); printed at exit as `drive-sim-lag`.
struct LagStats {
  static constexpr int kBins = 2001;
  std::array<std::uint64_t, kBins> bins{};
  std::uint64_t frames = 0;
  std::int64_t max_ns = 0;
  void add(std::int64_t lag_ns) {
    if (lag_ns < 0) lag_ns = 0;
    const std::int64_t ms = lag_ns / 1'000'000;
    ++bins[static_cast<std::size_t>(ms < kBins - 1 ? ms : kBins - 1)];
    ++frames;
    if (lag_ns > max_ns) max_ns = lag_ns;
  }
  int percentile_ms(double p) const {
    const auto want = static_cast<std::uint64_t>(p * static_cast<double>(frames));
    std::uint64_t seen = 0;
    for (int i = 0; i < kBins; ++i) {
      seen += bins[static_cast<std::size_t>(i)];
      if (seen > want) return i;
    }
    return kBins - 1;
  }
  // With the process's CPU time (user, system) over its wall time: how much of the (guest's)
  // CPU the drives took.
  void print(double wall_s) const {
    std::uint64_t over_100 = 0;
    for (int i = 100; i < kBins; ++i) over_100 += bins[static_cast<std::size_t>(i)];
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    auto sec = [](const timeval& t) {
      return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
    };
    std::printf(
        "drive-sim-lag frames=%" PRIu64 " median_ms=%d p99_ms=%d max_ms=%.1f over_100ms=%" PRIu64
        " cpu_user_s=%.2f cpu_sys_s=%.2f wall_s=%.2f\n",
        frames, frames ? percentile_ms(0.5) : 0, frames ? percentile_ms(0.99) : 0,
        static_cast<double>(max_ns) * 1e-6, over_100, sec(ru.ru_utime), sec(ru.ru_stime), wall_s);
  }
};

}  // namespace tandem::drive_sim
