// The loop's only view of time, injectable so that deadline arithmetic is tested without
// sleeping. MonotonicClock is CLOCK_MONOTONIC with absolute sleeps (TIMER_ABSTIME), as
// cyclictest uses.
#pragma once

#include <cstdint>

#include "base/monotonic_clock.h"

namespace armctl {

class LoopClock {
 public:
  virtual ~LoopClock() = default;
  [[nodiscard]] virtual std::int64_t now_ns() noexcept = 0;
  virtual void sleep_until_ns(std::int64_t deadline_ns) noexcept = 0;
};

class MonotonicClock final : public LoopClock {
 public:
  [[nodiscard]] std::int64_t now_ns() noexcept override { return monotonic_ns(); }
  void sleep_until_ns(std::int64_t deadline_ns) noexcept override {
    sleep_until_monotonic_ns(deadline_ns);
  }
};

// Where the next tick goes after tick k ended at time now_ns: t_{k+1} = t_0 + (k+1) T, unless
// that deadline has already passed (an overrun); then whole periods are skipped to the first
// deadline still in the future, never a catch-up burst.
struct DeadlinePlan {
  std::uint64_t next_k = 0;
  std::uint64_t skipped = 0;  // periods that get no tick
  bool overrun = false;
};

[[nodiscard]] constexpr DeadlinePlan plan_next_deadline(std::int64_t t0_ns, std::int64_t period_ns,
                                                        std::uint64_t k,
                                                        std::int64_t now_ns) noexcept {
  DeadlinePlan p;
  const std::int64_t next = t0_ns + static_cast<std::int64_t>(k + 1) * period_ns;
  if (now_ns < next) {
    p.next_k = k + 1;
    return p;
  }
  p.overrun = true;
  p.next_k = static_cast<std::uint64_t>((now_ns - t0_ns) / period_ns) + 1;
  p.skipped = p.next_k - (k + 1);
  return p;
}

}  // namespace armctl
