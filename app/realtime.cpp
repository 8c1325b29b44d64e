#include "app/realtime.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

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
  if (cfg.prefault_stack_kib > 0) {
    prefault_stack(cfg.prefault_stack_kib);
    r.applied.emplace_back("prefaulted " + std::to_string(cfg.prefault_stack_kib) + " KiB stack");
  }
  r.ok = r.failed.empty() || cfg.realtime != RealtimePolicy::required;
  return r;
}

}  // namespace tandem::app
