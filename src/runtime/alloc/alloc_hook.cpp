#include "runtime/alloc/alloc_hook.h"

#ifdef ARMCTL_SANITIZED
// AddressSanitizer owns malloc; nothing is counted in a sanitized build.
namespace armctl {
void count_allocations_on_this_thread(bool) noexcept {}
std::uint64_t counted_allocations() noexcept { return 0; }
std::uint64_t allocations_on_this_thread() noexcept { return 0; }
bool allocations_counted() noexcept { return false; }
}  // namespace armctl
#else

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <new>

// glibc's own allocator under its exported internal names: an interposing malloc must call
// these (not dlsym, which itself allocates). Reserved names by necessity, hence the NOLINT block.
// NOLINTBEGIN(bugprone-reserved-identifier,readability-identifier-naming)
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);
}
// NOLINTEND(bugprone-reserved-identifier,readability-identifier-naming)

namespace {
thread_local bool t_counting = false;
thread_local std::uint64_t t_allocations = 0;
std::atomic<std::uint64_t> g_allocations{0};

inline void note() noexcept {
  ++t_allocations;
  if (t_counting) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

namespace armctl {
void count_allocations_on_this_thread(bool on) noexcept { t_counting = on; }
std::uint64_t counted_allocations() noexcept {
  return g_allocations.load(std::memory_order_relaxed);
}
std::uint64_t allocations_on_this_thread() noexcept { return t_allocations; }
bool allocations_counted() noexcept { return true; }
}  // namespace armctl

// glibc lets a program interpose the malloc family; every C and C++ allocation of every
// library passes through here.
extern "C" {
void* malloc(std::size_t n) {
  note();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t size) {
  note();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) {
  note();
  return __libc_realloc(p, n);
}
void* aligned_alloc(std::size_t align, std::size_t n) {
  note();
  return __libc_memalign(align, n);
}
void* memalign(std::size_t align, std::size_t n) {
  note();
  return __libc_memalign(align, n);
}
int posix_memalign(void** out, std::size_t align, std::size_t n) {
  note();
  void* p = __libc_memalign(align, n);
  if (!p) return ENOMEM;
  *out = p;
  return 0;
}
void free(void* p) { __libc_free(p); }
}

void* operator new(std::size_t n) {
  if (void* p = malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, std::align_val_t a) {
  if (void* p = memalign(static_cast<std::size_t>(a), n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n, std::align_val_t a) { return operator new(n, a); }
void operator delete(void* p) noexcept { free(p); }
void operator delete[](void* p) noexcept { free(p); }
void operator delete(void* p, std::size_t) noexcept { free(p); }
void operator delete[](void* p, std::size_t) noexcept { free(p); }
void operator delete(void* p, std::align_val_t) noexcept { free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { free(p); }
#endif  // ARMCTL_SANITIZED
