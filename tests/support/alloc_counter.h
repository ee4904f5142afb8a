// The unit tests count allocations with the daemon's own hook (runtime/alloc/alloc_hook.h),
// which sees malloc, calloc, realloc, the aligned allocators and operator new alike.
#pragma once

#include <gtest/gtest.h>

#include <cstddef>

#include "runtime/alloc/alloc_hook.h"

namespace armctl::test {
// Heap allocations made so far by the calling thread.
[[nodiscard]] inline std::size_t allocations_on_this_thread() noexcept {
  return static_cast<std::size_t>(armctl::allocations_on_this_thread());
}
}  // namespace armctl::test

// In a sanitizer build the sanitizer owns malloc and nothing is counted: a test that asserts
// "no allocation" would pass without looking, so it is skipped (it runs in the normal build).
#define ARMCTL_SKIP_IF_ALLOCATIONS_UNCOUNTED()                                         \
  do {                                                                                 \
    if (!::armctl::allocations_counted()) {                                            \
      GTEST_SKIP() << "sanitizer build: malloc belongs to the sanitizer, not counted"; \
    }                                                                                  \
  } while (false)
