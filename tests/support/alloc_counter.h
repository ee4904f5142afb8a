#pragma once
#include <cstddef>

namespace armctl::test {
// Heap allocations (operator new) made so far by the calling thread.
[[nodiscard]] std::size_t allocations_on_this_thread() noexcept;
}  // namespace armctl::test
