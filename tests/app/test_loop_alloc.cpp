// Real-time proof for the whole loop: over 10,000 closed-loop ticks after start-up (HAL read
// over the CANopen master and the simulated bus, state estimation, 50-step MLP rollout,
// control, safety, HAL write, telemetry push) the loop thread makes no heap allocation.
// Global operator new/delete are replaced here and, on glibc without AddressSanitizer, the
// malloc family too. Only allocations made on the thread that is counting are counted, so the
// logger and watchdog threads (which may allocate in stdio) do not blur the result.
#include <gtest/gtest.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <new>
#include <unistd.h>

#include "sim_fixture.hpp"

namespace {

thread_local bool t_counting = false;
std::atomic<long> g_allocations{0};

void note() {
  if (t_counting) g_allocations.fetch_add(1, std::memory_order_relaxed);
}

void* counted(std::size_t n) {
  note();
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}

void* counted_aligned(std::size_t n, std::align_val_t al) {
  note();
  const auto a = static_cast<std::size_t>(al);
  void* p = nullptr;
  if (posix_memalign(&p, a < sizeof(void*) ? sizeof(void*) : a, n == 0 ? 1 : n) == 0) return p;
  throw std::bad_alloc();
}

}  // namespace

void* operator new(std::size_t n) { return counted(n); }
void* operator new[](std::size_t n) { return counted(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  note();
  return std::malloc(n == 0 ? 1 : n);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  note();
  return std::malloc(n == 0 ? 1 : n);
}
void* operator new(std::size_t n, std::align_val_t al) { return counted_aligned(n, al); }
void* operator new[](std::size_t n, std::align_val_t al) { return counted_aligned(n, al); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
extern "C" {
void* __libc_malloc(std::size_t);
void __libc_free(void*);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void* malloc(std::size_t n) noexcept {
  note();
  return __libc_malloc(n);
}
void free(void* p) noexcept { __libc_free(p); }
void* calloc(std::size_t c, std::size_t n) noexcept {
  note();
  return __libc_calloc(c, n);
}
void* realloc(void* p, std::size_t n) noexcept {
  note();
  return __libc_realloc(p, n);
}
int posix_memalign(void** out, std::size_t al, std::size_t n) noexcept {
  note();
  if (al < sizeof(void*) || (al & (al - 1)) != 0) return EINVAL;
  void* p = __libc_memalign(al, n);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
}
#endif

using namespace tandem;
using namespace tandem::app;
using namespace tandem::app::testing;

namespace {

constexpr std::uint64_t kFrom = 1000;  // start-up done, window full, running
constexpr std::uint64_t kTicks = 10'000;

// Counts on the loop thread from kFrom to kFrom + kTicks; `leak_at` allocates once on purpose
// (the self-test that proves the counter sees the loop thread).
class Window final : public TickHook {
 public:
  explicit Window(std::uint64_t leak_at) : leak_at_(leak_at) {}
  void before_tick(const TickTiming& t) override {
    if (t.index == kFrom) t_counting = true;
    if (t.index == leak_at_) sink_ = new int(static_cast<int>(t.index));
    if (t.index == kFrom + kTicks) {
      t_counting = false;
      done_ = true;
    }
  }
  bool done() const { return done_; }
  ~Window() override { delete sink_; }

 private:
  std::uint64_t leak_at_;
  int* volatile sink_ = nullptr;
  bool done_ = false;
};

long count_loop_allocations(std::uint64_t leak_at, ctrl::ControlMode mode) {
  Config c = sim_config("open_long", 60.0, mode);
  c.telemetry.log_path = "/tmp/tandem_app_alloc_" + std::to_string(getpid()) + ".csv";
  auto sys = make_system(c);
  if (!sys) return -1;
  Window w(leak_at);
  sys->set_hook(&w);
  g_allocations.store(0);
  std::atomic<bool> stop{false};
  sys->run(stop);
  t_counting = false;
  EXPECT_TRUE(w.done()) << "run ended after " << sys->runner().stats().ticks << " ticks";
  EXPECT_EQ(sys->safety().state(), ctrl::SafetyState::safe_stop) << fault_list(*sys);
  EXPECT_GT(sys->tick().last_prediction_steps(), 0);
  sys->finish();
  std::remove(c.telemetry.log_path.c_str());
  return g_allocations.load();
}

}  // namespace

TEST(LoopAllocations, CounterSeesAnAllocationOnTheLoopThread) {
  // operator new and, where replaced, the malloc under it: one or two counts.
  EXPECT_GE(count_loop_allocations(kFrom + 10, ctrl::ControlMode::follow), 1);
}

TEST(LoopAllocations, NoneOverTenThousandTicksFollow) {
  EXPECT_EQ(count_loop_allocations(~0ULL, ctrl::ControlMode::follow), 0);
}

TEST(LoopAllocations, NoneOverTenThousandTicksIntent) {
  EXPECT_EQ(count_loop_allocations(~0ULL, ctrl::ControlMode::intent), 0);
}
