// Real-time proof: after start-up, predictor ticks (push + predict) make no heap allocation.
// Every global operator new/delete is replaced here and, on glibc without AddressSanitizer
// (which owns malloc itself), the malloc family too, so an allocation hidden in Eigen, the
// standard library or a C helper is counted as well.
#include <gtest/gtest.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <new>

#include "estimator/baselines.hpp"
#include "estimator/denormals.hpp"
#include "estimator/iterated_predictor.hpp"
#include "estimator/emulation.hpp"
#include "estimator/mlp_fixed.hpp"
#include "estimator/random_mlp.hpp"
#include "estimator/reference_model.hpp"

namespace {

std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};

void note_allocation() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}

void* counted_new(std::size_t n) {
  note_allocation();
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}

void* counted_new_aligned(std::size_t n, std::align_val_t al) {
  note_allocation();
  const auto a = static_cast<std::size_t>(al);
  void* p = nullptr;
  if (posix_memalign(&p, a < sizeof(void*) ? sizeof(void*) : a, n == 0 ? 1 : n) == 0) return p;
  throw std::bad_alloc();
}

}  // namespace

void* operator new(std::size_t n) { return counted_new(n); }
void* operator new[](std::size_t n) { return counted_new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  note_allocation();
  return std::malloc(n == 0 ? 1 : n);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void* operator new(std::size_t n, std::align_val_t al) { return counted_new_aligned(n, al); }
void* operator new[](std::size_t n, std::align_val_t al) { return counted_new_aligned(n, al); }
void* operator new(std::size_t n, std::align_val_t al, const std::nothrow_t&) noexcept {
  try {
    return counted_new_aligned(n, al);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, std::align_val_t al, const std::nothrow_t& t) noexcept {
  return operator new(n, al, t);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }

#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
#define TANDEM_COUNTS_MALLOC 1
// glibc's own entry points, which its malloc/free are aliases of.
extern "C" {
void* __libc_malloc(std::size_t);
void __libc_free(void*);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);

void* malloc(std::size_t n) noexcept {
  note_allocation();
  return __libc_malloc(n);
}
void free(void* p) noexcept { __libc_free(p); }
void* calloc(std::size_t count, std::size_t size) noexcept {
  note_allocation();
  return __libc_calloc(count, size);
}
void* realloc(void* p, std::size_t n) noexcept {
  note_allocation();
  return __libc_realloc(p, n);
}
void* memalign(std::size_t al, std::size_t n) noexcept {
  note_allocation();
  return __libc_memalign(al, n);
}
void* aligned_alloc(std::size_t al, std::size_t n) noexcept {
  note_allocation();
  return __libc_memalign(al, n);
}
int posix_memalign(void** out, std::size_t al, std::size_t n) noexcept {
  note_allocation();
  if (al < sizeof(void*) || (al & (al - 1)) != 0) return EINVAL;
  void* p = __libc_memalign(al, n);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
}
#else
#define TANDEM_COUNTS_MALLOC 0
#endif

namespace tandem::est {
namespace {

// Keeps the compiler from eliding an allocation in the self-tests.
void* volatile g_sink = nullptr;

class CountAllocations {
 public:
  CountAllocations() {
    g_allocations.store(0);
    g_counting.store(true);
  }
  ~CountAllocations() { g_counting.store(false); }
  long count() const { return g_allocations.load(); }
};

TEST(AllocCounter, SeesOperatorNew) {
  long n = 0;
  {
    CountAllocations c;
    g_sink = new int(5);
    n = c.count();
  }
  delete static_cast<int*>(g_sink);
  EXPECT_GE(n, 1);
}

TEST(AllocCounter, SeesMallocWhereItCanBeReplaced) {
  if (!TANDEM_COUNTS_MALLOC) GTEST_SKIP() << "malloc belongs to the sanitizer runtime here";
  long n = 0;
  {
    CountAllocations c;
    g_sink = std::malloc(64);
    n = c.count();
  }
  std::free(g_sink);
  EXPECT_GE(n, 1);
}

// Start-up (construction, first full window, one prediction at each horizon) happens outside
// the counted region; then 10,000 ticks of push + predict, mostly at the controller's horizon
// and every tenth at the evaluation's. Float-MLP rollouts take ~25-70 ms each under qemu, so
// emulated runs do fewer ticks (the code path per tick is the same every tick).
void expect_no_allocation(Predictor& p, bool heavy) {
  const int ticks = heavy ? testing::scaled(10000, 300, "ticks") : 10000;
  flush_denormals();
  auto out = std::make_unique<Prediction>();
  long t = 0;
  for (; t < kWindow; ++t) p.push(testing::table_signal(t, 3));
  p.predict(kHorizon, *out);
  p.predict(kMaxHorizon, *out);
  double checksum = 0.0;
  long n = 0;
  {
    CountAllocations c;
    for (int i = 0; i < ticks; ++i, ++t) {
      p.push(testing::table_signal(t, 3));
      p.predict(i % 10 == 0 ? kMaxHorizon : kHorizon, *out);
      checksum += static_cast<double>((*out)[kHorizon - 1][0]);
    }
    n = c.count();
  }
  EXPECT_EQ(n, 0) << p.name() << " allocated during " << ticks << " ticks";
  EXPECT_TRUE(std::isfinite(checksum)) << p.name();
}

TEST(NoAllocation, FloatIteratedPredictor) {
  auto p = std::make_unique<FloatIteratedPredictor>(testing::random_mlp(1, Activation::tanh, 1.0));
  expect_no_allocation(*p, true);
}

TEST(NoAllocation, FloatPlainPredictor) {
  auto p = std::make_unique<FloatPlainPredictor>(testing::random_mlp(2, Activation::relu, 1.2));
  expect_no_allocation(*p, true);
}

TEST(NoAllocation, Poly8Predictor) {
  auto p = std::make_unique<Poly8Predictor>();
  expect_no_allocation(*p, false);
}

TEST(NoAllocation, ConstVelPredictor) {
  auto p = std::make_unique<ConstVelPredictor>();
  expect_no_allocation(*p, false);
}

// e1's integer predictor (estimator/mlp_fixed.hpp), both modes, on a reference model.
TEST(NoAllocation, FixedIteratedPredictor) {
  const ModelFile model = make_reference_model({.seed = 5, .activation = Activation::tanh});
  auto net = std::make_unique<FixedMlp>();
  ASSERT_EQ(net->init(model), "");
  for (const auto mode : {FixedIteratedPredictor::Mode::carry, FixedIteratedPredictor::Mode::plain}) {
    auto p = std::make_unique<FixedIteratedPredictor>(*net, mode);
    expect_no_allocation(*p, true);
  }
}

}  // namespace
}  // namespace tandem::est
