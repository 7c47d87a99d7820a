#include "support/alloc_counter.hpp"

#include <atomic>
#include <cstdlib>
#include <new>

namespace {
std::atomic<std::size_t> g_count{0};

void bump() noexcept {
  g_count.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

namespace forcesense::test {
std::size_t allocation_count() noexcept {
  return g_count.load(std::memory_order_relaxed);
}
}  // namespace forcesense::test

#if defined(FORCESENSE_SANITIZED)
// The sanitizers interpose malloc themselves: count operator new only.
namespace forcesense::test {
bool allocations_counted_via_malloc() noexcept {
  return false;
}
}  // namespace forcesense::test

void* operator new(std::size_t n) {
  bump();
  if (void* p = std::malloc(n == 0 ? 1 : n)) {
    return p;
  }
  throw std::bad_alloc();
}

void* operator new[](std::size_t n) {
  bump();
  if (void* p = std::malloc(n == 0 ? 1 : n)) {
    return p;
  }
  throw std::bad_alloc();
}

void operator delete(void* p) noexcept {
  std::free(p);
}

void operator delete[](void* p) noexcept {
  std::free(p);
}

void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}

void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}

#else
// glibc's internal entry points: the executable's malloc below interposes the C library's for
// every caller (libstdc++'s operator new included), and forwards to these.
extern "C" {
void* __libc_malloc(std::size_t);                 // NOLINT(bugprone-reserved-identifier)
void* __libc_calloc(std::size_t, std::size_t);    // NOLINT(bugprone-reserved-identifier)
void* __libc_realloc(void*, std::size_t);         // NOLINT(bugprone-reserved-identifier)
void* __libc_memalign(std::size_t, std::size_t);  // NOLINT(bugprone-reserved-identifier)
void __libc_free(void*);                          // NOLINT(bugprone-reserved-identifier)

void* malloc(std::size_t n) {
  bump();
  return __libc_malloc(n);
}

void* calloc(std::size_t n, std::size_t size) {
  bump();
  return __libc_calloc(n, size);
}

void* realloc(void* p, std::size_t n) {
  bump();
  return __libc_realloc(p, n);
}

void* memalign(std::size_t alignment, std::size_t n) {
  bump();
  return __libc_memalign(alignment, n);
}

void* aligned_alloc(std::size_t alignment, std::size_t n) {
  bump();
  return __libc_memalign(alignment, n);
}

int posix_memalign(void** out, std::size_t alignment, std::size_t n) {
  bump();
  void* p = __libc_memalign(alignment, n);
  if (p == nullptr) {
    return 12;  // ENOMEM
  }
  *out = p;
  return 0;
}

void free(void* p) {
  __libc_free(p);
}
}

namespace forcesense::test {
bool allocations_counted_via_malloc() noexcept {
  return true;
}
}  // namespace forcesense::test
#endif
