#pragma once
// Heap allocations of the calling thread, counted at the allocator itself (Drake's
// limit_malloc idea): an executable that links tests/support/malloc_limiter.cpp gets its own
// malloc, calloc, realloc, aligned_alloc, posix_memalign and memalign, which count while a
// MallocLimiter of the same thread is alive and then hand over to glibc's allocator. operator
// new (libstdc++ calls malloc) and Eigen (std::malloc, or aligned_alloc/posix_memalign) are
// therefore both seen, which counting operator new alone would miss for Eigen temporaries.
// Per thread, so the middleware's own threads (receive, discovery) are not mistaken for the loop.

namespace hil::test {

class MallocLimiter {
 public:
  MallocLimiter();   // resets this thread's count and starts counting
  ~MallocLimiter();  // stops counting
  MallocLimiter(const MallocLimiter&) = delete;
  MallocLimiter& operator=(const MallocLimiter&) = delete;
  // Allocations this thread made since construction.
  [[nodiscard]] long count() const;
};

}  // namespace hil::test
