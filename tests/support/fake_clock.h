// The unit tests' one loop clock. Time advances only by sleeping, by the clock being read
// (per_read_ns) and by work a fake backend charges to it, so deadline arithmetic is tested
// without sleeping and a loop runs as fast as the CPU allows. With every cost 0 (the default),
// each tick wakes exactly on its deadline and never overruns.
#pragma once

#include <cstdint>

#include "runtime/loop_clock.h"

namespace armctl::test {

class FakeClock final : public LoopClock {
 public:
  explicit FakeClock(std::int64_t start_ns = 1'000'000'000, std::int64_t wake_latency_ns = 0)
      : now(start_ns), latency_ns(wake_latency_ns) {}

  std::int64_t now_ns() noexcept override {
    const std::int64_t t = now;
    now += per_read_ns;
    return t;
  }
  // Wakes latency_ns after the deadline, and once stall_ns later still (a SIGSTOP).
  void sleep_until_ns(std::int64_t deadline_ns) noexcept override {
    if (deadline_ns > now) now = deadline_ns;
    now += latency_ns + stall_ns;
    stall_ns = 0;
  }
  // Time the caller spends working [ns].
  void work(std::int64_t ns) noexcept { now += ns; }

  std::int64_t now;              // [ns]
  std::int64_t latency_ns;       // every wake-up's lateness
  std::int64_t per_read_ns = 0;  // time that passes between two clock reads
  std::int64_t stall_ns = 0;     // the next wake-up's extra lateness (then 0 again)
};

}  // namespace armctl::test
