// Counts heap allocations in the real-time test binary: malloc, calloc, realloc, aligned_alloc,
// posix_memalign, memalign and every operator new (which allocate through malloc here). Eigen's
// heap use goes through malloc, so it is counted too. Under the sanitizers, which own malloc,
// only operator new is counted (allocations_counted_via_malloc() says which).
#pragma once

#include <cstddef>

namespace forcesense::test {

/// Number of allocations since the program started.
std::size_t allocation_count() noexcept;

/// True when the malloc family itself is counted (false in sanitizer builds).
bool allocations_counted_via_malloc() noexcept;

/// Keeps the compiler from eliding an allocation whose result is otherwise unused (Clang may
/// remove a new/delete pair entirely), so that the counter's self-test means something.
inline void escape(const void* p) noexcept {
  asm volatile("" : : "g"(p) : "memory");
}

/// Allocations made since construction.
class AllocationCounter {
 public:
  AllocationCounter() noexcept : start_(allocation_count()) {}

  [[nodiscard]] std::size_t count() const noexcept { return allocation_count() - start_; }

 private:
  std::size_t start_;
};

}  // namespace forcesense::test
