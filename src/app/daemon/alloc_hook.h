// Counts heap allocations made by threads that opted in (the loop thread), so the daemon can
// prove at run time that its loop allocates nothing. Linked into armctld only: it replaces the
// global operator new and malloc family.
#pragma once

#include <cstdint>

namespace armctl {

// Starts (true) or stops counting allocations made by the calling thread.
void count_allocations_on_this_thread(bool on) noexcept;
// Allocations counted so far, over all opted-in threads.
[[nodiscard]] std::uint64_t counted_allocations() noexcept;
// False in a sanitizer build, where the sanitizer owns malloc and nothing is counted.
[[nodiscard]] bool allocations_counted() noexcept;

}  // namespace armctl
