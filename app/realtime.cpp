#include "app/realtime.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#if defined(__x86_64__)
#include <xmmintrin.h>
#endif

#include <cerrno>
#include <cstring>

namespace tandem::app {

namespace {

// Touch `kib` of stack now so the loop never takes a page fault growing it. noinline keeps
// the compiler from folding the buffer away.
[[gnu::noinline]] void prefault_stack(int kib) {
  constexpr int kChunk = 64 * 1024;
  unsigned char buf[kChunk];
  std::memset(buf, 0, sizeof buf);
  asm volatile("" : : "r"(buf) : "memory");  // the stores must happen
  if (kib > 64) prefault_stack(kib - 64);
}

// Denormal floats cost ~100 cycles each on x86 and aarch64 alike; a decaying filter state or a
// tiny activation can make a tick many times slower. Flush-to-zero (and denormals-are-zero on
// x86) for this thread. The float32 model outputs keep their bits unless a value is denormal.
bool flush_denormals() {
#if defined(__x86_64__)
  _mm_setcsr(_mm_getcsr() | 0x8040u);  // FTZ (bit 15) | DAZ (bit 6)
  return (_mm_getcsr() & 0x8040u) == 0x8040u;
#elif defined(__aarch64__)
  std::uint64_t fpcr = 0;
  asm volatile("mrs %0, fpcr" : "=r"(fpcr));
  fpcr |= (1ull << 24);  // FZ
  asm volatile("msr fpcr, %0" : : "r"(fpcr));
  asm volatile("mrs %0, fpcr" : "=r"(fpcr));
  return (fpcr & (1ull << 24)) != 0;
#else
  return false;
#endif
}

}  // namespace

RealtimeReport apply_realtime(const LoopConfig& cfg) {
  RealtimeReport r;
  if (cfg.realtime == RealtimePolicy::off) return r;
  if (cfg.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      r.applied.emplace_back("mlockall");
    } else {
      r.failed.emplace_back(std::string("mlockall: ") + std::strerror(errno));
    }
  }
  if (cfg.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<unsigned>(cfg.cpu), &set);
    const int rc = pthread_setaffinity_np(pthread_self(), sizeof set, &set);
    if (rc == 0) {
      r.applied.emplace_back("cpu affinity " + std::to_string(cfg.cpu));
    } else {
      r.failed.emplace_back("cpu affinity " + std::to_string(cfg.cpu) + ": " + std::strerror(rc));
    }
  }
  if (cfg.sched_fifo_priority > 0) {
    sched_param sp{};
    sp.sched_priority = cfg.sched_fifo_priority;
    const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    if (rc == 0) {
      r.applied.emplace_back("SCHED_FIFO priority " + std::to_string(cfg.sched_fifo_priority));
    } else {
      r.failed.emplace_back("SCHED_FIFO priority " + std::to_string(cfg.sched_fifo_priority) +
                            ": " + std::strerror(rc));
    }
  }
  if (cfg.flush_denormals) {
    if (flush_denormals()) {
      r.applied.emplace_back("denormals flushed to zero");
    } else {
      r.failed.emplace_back("flush_denormals: not supported on this CPU");
    }
  }
  if (cfg.prefault_stack_kib > 0) {
    // Touching more than the stack may grow to is a crash, not a precaution: refuse it. The
    // margin leaves room for the frames below this one.
    rlimit lim{};
    const bool limited = getrlimit(RLIMIT_STACK, &lim) == 0 && lim.rlim_cur != RLIM_INFINITY;
    const auto want = static_cast<rlim_t>(cfg.prefault_stack_kib) * 1024u;
    if (limited && want + 256u * 1024u > lim.rlim_cur) {
      r.failed.emplace_back("prefault_stack_kib " + std::to_string(cfg.prefault_stack_kib) +
                            ": more than the stack limit (" + std::to_string(lim.rlim_cur / 1024) +
                            " KiB, less 256 KiB for the frames below the loop)");
    } else {
      prefault_stack(cfg.prefault_stack_kib);
      r.applied.emplace_back("prefaulted " + std::to_string(cfg.prefault_stack_kib) + " KiB stack");
    }
  }
  r.ok = r.failed.empty() || cfg.realtime != RealtimePolicy::required;
  return r;
}

}  // namespace tandem::app
