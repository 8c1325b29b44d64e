#include "estimator/denormals.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cfloat>
#include <cstdint>
#include <thread>

namespace tandem::est {
namespace {

// volatile so the arithmetic happens at run time under the thread's FP mode.
volatile float g_smallest_normal = FLT_MIN;
volatile float g_half = 0.5f;

// Out of line: GCC may move inline float arithmetic across the MXCSR write, but not a call.
[[gnu::noinline]] float halve_smallest_normal() { return g_smallest_normal * g_half; }

TEST(Denormals, FlushedAfterEnableOnThisThread) {
  // In a thread of its own so the mode does not leak into the rest of the process (it is
  // per thread; new threads inherit their creator's).
  std::thread([] {
    const float before = halve_smallest_normal();
    if (!flush_denormals()) GTEST_SKIP() << "no flush-to-zero control on this target";
    EXPECT_TRUE(denormals_flushed());
    // Compared as bits: with DAZ on, a float compare would read the denormal as zero.
    EXPECT_NE(std::bit_cast<std::uint32_t>(before), 0u) << "denormals were flushed before enabling";
    const float after = halve_smallest_normal();
    EXPECT_EQ(std::bit_cast<std::uint32_t>(after), 0u);
  }).join();
}

}  // namespace
}  // namespace tandem::est
