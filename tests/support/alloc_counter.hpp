#pragma once
// The counting allocator behind every real-time proof ("no heap allocation after start-up").
// It replaces every global operator new/delete and, on glibc without AddressSanitizer (which
// owns malloc itself), the malloc family too, so an allocation hidden in Eigen, the standard
// library or a C helper is counted as well.
//
// Include this header in exactly ONE translation unit of a test executable: it defines the
// replacement functions, which the linker accepts once per program.
//
// Counting is per thread: only allocations made on a thread that turned counting on are
// counted, so logger or watchdog threads (which may allocate in stdio) do not blur a proof
// about the loop thread, while a single-threaded test sees everything it does.
#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <new>

#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
#define TANDEM_COUNTS_MALLOC 1
// glibc's own entry points, which its malloc/free are aliases of.
extern "C" {
void* __libc_malloc(std::size_t);
void __libc_free(void*);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
}
#else
#define TANDEM_COUNTS_MALLOC 0
#endif

namespace tandem::testing {

namespace alloc_detail {
inline thread_local bool t_counting = false;
inline std::atomic<long> g_allocations{0};

inline void note() {
  if (t_counting) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
// The allocation under operator new, not counted a second time.
inline void* raw(std::size_t n) {
#if TANDEM_COUNTS_MALLOC
  return __libc_malloc(n == 0 ? 1 : n);
#else
  return std::malloc(n == 0 ? 1 : n);
#endif
}
inline void* raw_aligned(std::size_t n, std::size_t al) {
  if (al < sizeof(void*)) al = sizeof(void*);
#if TANDEM_COUNTS_MALLOC
  return __libc_memalign(al, n == 0 ? 1 : n);
#else
  void* p = nullptr;
  return posix_memalign(&p, al, n == 0 ? 1 : n) == 0 ? p : nullptr;
#endif
}
inline void release(void* p) {
#if TANDEM_COUNTS_MALLOC
  __libc_free(p);
#else
  std::free(p);
#endif
}
}  // namespace alloc_detail

// Turns counting on or off for the calling thread (a loop hook calls it on the loop thread).
inline void count_allocations_on_this_thread(bool on) { alloc_detail::t_counting = on; }
inline long allocations() { return alloc_detail::g_allocations.load(); }
inline void reset_allocations() { alloc_detail::g_allocations.store(0); }

// Counts what the calling thread allocates while it lives.
class CountAllocations {
 public:
  CountAllocations() {
    reset_allocations();
    count_allocations_on_this_thread(true);
  }
  ~CountAllocations() { count_allocations_on_this_thread(false); }
  CountAllocations(const CountAllocations&) = delete;
  CountAllocations& operator=(const CountAllocations&) = delete;
  long count() const { return allocations(); }
};

}  // namespace tandem::testing

// GCC sees memory from a replaced operator new reach free() through an inlined operator
// delete and cannot tell that malloc is underneath.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif

void* operator new(std::size_t n) {
  tandem::testing::alloc_detail::note();
  if (void* p = tandem::testing::alloc_detail::raw(n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  tandem::testing::alloc_detail::note();
  return tandem::testing::alloc_detail::raw(n);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void* operator new(std::size_t n, std::align_val_t al, const std::nothrow_t&) noexcept {
  tandem::testing::alloc_detail::note();
  return tandem::testing::alloc_detail::raw_aligned(n, static_cast<std::size_t>(al));
}
void* operator new(std::size_t n, std::align_val_t al) {
  if (void* p = operator new(n, al, std::nothrow)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n, std::align_val_t al) { return operator new(n, al); }
void* operator new[](std::size_t n, std::align_val_t al, const std::nothrow_t& t) noexcept {
  return operator new(n, al, t);
}
void operator delete(void* p) noexcept { tandem::testing::alloc_detail::release(p); }
void operator delete[](void* p) noexcept { operator delete(p); }
void operator delete(void* p, std::size_t) noexcept { operator delete(p); }
void operator delete[](void* p, std::size_t) noexcept { operator delete(p); }
void operator delete(void* p, std::align_val_t) noexcept { operator delete(p); }
void operator delete[](void* p, std::align_val_t) noexcept { operator delete(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { operator delete(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { operator delete(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { operator delete(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { operator delete(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept {
  operator delete(p);
}
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept {
  operator delete(p);
}

#if TANDEM_COUNTS_MALLOC
extern "C" {
void* malloc(std::size_t n) noexcept {
  tandem::testing::alloc_detail::note();
  return __libc_malloc(n);
}
void free(void* p) noexcept { __libc_free(p); }
void* calloc(std::size_t count, std::size_t size) noexcept {
  tandem::testing::alloc_detail::note();
  return __libc_calloc(count, size);
}
void* realloc(void* p, std::size_t n) noexcept {
  tandem::testing::alloc_detail::note();
  return __libc_realloc(p, n);
}
void* memalign(std::size_t al, std::size_t n) noexcept {
  tandem::testing::alloc_detail::note();
  return __libc_memalign(al, n);
}
void* aligned_alloc(std::size_t al, std::size_t n) noexcept {
  tandem::testing::alloc_detail::note();
  return __libc_memalign(al, n);
}
int posix_memalign(void** out, std::size_t al, std::size_t n) noexcept {
  tandem::testing::alloc_detail::note();
  if (al < sizeof(void*) || (al & (al - 1)) != 0) return EINVAL;
  void* p = __libc_memalign(al, n);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
}
#endif
