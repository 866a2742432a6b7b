#include "malloc_limiter.hpp"

#include <cerrno>
#include <cstddef>

// glibc exports its allocator under these names too; ours forward to them.
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
}

namespace {
// Plain thread_local ints: no constructor, so touching them from inside malloc never allocates.
thread_local bool t_counting = false;
thread_local long t_allocations = 0;

inline void note() noexcept {
  if (t_counting) ++t_allocations;
}
}  // namespace

extern "C" {
void* malloc(std::size_t size) {
  note();
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) {
  note();
  return __libc_calloc(count, size);
}
void* realloc(void* p, std::size_t size) {
  note();
  return __libc_realloc(p, size);
}
void* memalign(std::size_t alignment, std::size_t size) {
  note();
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) {
  note();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  note();
  if (alignment % sizeof(void*) != 0 || (alignment & (alignment - 1)) != 0) return EINVAL;
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
}

namespace hil::test {

MallocLimiter::MallocLimiter() {
  t_allocations = 0;
  t_counting = true;
}
MallocLimiter::~MallocLimiter() { t_counting = false; }
long MallocLimiter::count() const { return t_allocations; }

}  // namespace hil::test
