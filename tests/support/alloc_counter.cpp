#include "support/alloc_counter.hpp"

#include <atomic>
#include <cstddef>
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

// Every replaceable form, so that no allocation made by one form is freed by another's
// (ASan reports such mismatches).
namespace {
void* counted(std::size_t n, std::size_t alignment) noexcept {
  bump();
  n = n == 0 ? 1 : n;
  if (alignment <= alignof(std::max_align_t)) {
    return std::malloc(n);
  }
  return std::aligned_alloc(alignment, (n + alignment - 1) / alignment * alignment);
}

void* counted_or_throw(std::size_t n, std::size_t alignment) {
  if (void* p = counted(n, alignment)) {
    return p;
  }
  throw std::bad_alloc();
}
}  // namespace

void* operator new(std::size_t n) {
  return counted_or_throw(n, 0);
}

void* operator new[](std::size_t n) {
  return counted_or_throw(n, 0);
}

void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  return counted(n, 0);
}

void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  return counted(n, 0);
}

void* operator new(std::size_t n, std::align_val_t a) {
  return counted_or_throw(n, static_cast<std::size_t>(a));
}

void* operator new[](std::size_t n, std::align_val_t a) {
  return counted_or_throw(n, static_cast<std::size_t>(a));
}

void* operator new(std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  return counted(n, static_cast<std::size_t>(a));
}

void* operator new[](std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  return counted(n, static_cast<std::size_t>(a));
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

void operator delete(void* p, const std::nothrow_t&) noexcept {
  std::free(p);
}

void operator delete[](void* p, const std::nothrow_t&) noexcept {
  std::free(p);
}

void operator delete(void* p, std::align_val_t) noexcept {
  std::free(p);
}

void operator delete[](void* p, std::align_val_t) noexcept {
  std::free(p);
}

void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}

void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}

void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept {
  std::free(p);
}

void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept {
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
