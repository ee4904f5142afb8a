// CLOCK_MONOTONIC in nanoseconds, and absolute sleeps on it (TIMER_ABSTIME, as cyclictest
// uses): a late wake-up does not push the next deadline. Allocation-free and async-signal-safe,
// so that the loop and the last-resort handler may use them.
#pragma once

#include <cerrno>
#include <cstdint>
#include <ctime>

namespace armctl {

[[nodiscard]] inline std::int64_t monotonic_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// Sleeps until CLOCK_MONOTONIC reads deadline_ns; a signal's EINTR sleeps again to the same
// deadline.
inline void sleep_until_monotonic_ns(std::int64_t deadline_ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(deadline_ns % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

}  // namespace armctl
