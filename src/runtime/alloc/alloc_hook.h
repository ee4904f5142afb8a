// Counts heap allocations, so that the daemon proves at run time that its loop allocates
// nothing, and the unit tests prove it of every real-time path. It interposes glibc's malloc
// family and replaces the global operator new, so every C and C++ allocation of every library
// is seen. Linked (as the object library armctl_alloc_hook) into armctld and the unit tests
// only; a sanitizer build compiles it to no-ops, since the sanitizer owns malloc.
#pragma once

#include <cstdint>

namespace armctl {

// Starts (true) or stops counting allocations made by the calling thread.
void count_allocations_on_this_thread(bool on) noexcept;
// Allocations counted so far, over all opted-in threads.
[[nodiscard]] std::uint64_t counted_allocations() noexcept;
// Every allocation the calling thread has made since it began (counted or not), for tests.
[[nodiscard]] std::uint64_t allocations_on_this_thread() noexcept;
// False in a sanitizer build, where the sanitizer owns malloc and nothing is counted.
[[nodiscard]] bool allocations_counted() noexcept;

}  // namespace armctl
