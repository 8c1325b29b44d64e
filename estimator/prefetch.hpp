#pragma once
// Bringing a working set into the cache before it is needed: one load per 64-byte line. A
// real-time loop that idles most of its period finds its weights evicted at every wake-up
// (other processes, the simulator, the kernel); reading them shortly before the deadline moves
// that cost out of the tick. Reads only: results are unchanged.
#include <cstddef>
#include <cstdint>

namespace tandem::est {

inline void touch_lines(const void* data, std::size_t bytes) {
  const auto* p = static_cast<const volatile std::uint8_t*>(data);
  for (std::size_t i = 0; i < bytes; i += 64) (void)p[i];
  if (bytes > 0) (void)p[bytes - 1];
}

}  // namespace tandem::est
