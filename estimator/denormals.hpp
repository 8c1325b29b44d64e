#pragma once
// Flush denormal floats to zero on the calling thread. A network whose activations decay
// towards zero can otherwise hit denormal operands, which cost ~100 cycles each on x86 and make
// the tick's duration depend on the data. Call once at the start of every real-time thread
// (the setting is per thread and inherited by threads it creates afterwards).
#include <cstdint>

#if defined(__SSE__) || defined(__x86_64__)
#include <xmmintrin.h>
#endif

namespace tandem::est {

// True when this CPU has the controls and they are now set; false on targets without them.
inline bool flush_denormals() {
#if defined(__SSE__) || defined(__x86_64__)
  // FTZ (bit 15): denormal results become zero; DAZ (bit 6): denormal inputs read as zero.
  _mm_setcsr(_mm_getcsr() | 0x8040u);
  return true;
#elif defined(__aarch64__)
  // FPCR.FZ (bit 24) flushes both denormal inputs and results for single and double.
  std::uint64_t fpcr;
  __asm__ __volatile__("mrs %0, fpcr" : "=r"(fpcr));
  fpcr |= (std::uint64_t{1} << 24);
  __asm__ __volatile__("msr fpcr, %0" : : "r"(fpcr));
  return true;
#else
  return false;
#endif
}

// Whether denormals are flushed on this thread right now (for tests and start-up logs).
inline bool denormals_flushed() {
#if defined(__SSE__) || defined(__x86_64__)
  return (_mm_getcsr() & 0x8040u) == 0x8040u;
#elif defined(__aarch64__)
  std::uint64_t fpcr;
  __asm__ __volatile__("mrs %0, fpcr" : "=r"(fpcr));
  return (fpcr & (std::uint64_t{1} << 24)) != 0;
#else
  return false;
#endif
}

}  // namespace tandem::est
