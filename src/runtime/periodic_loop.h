// The fixed-step loop: absolute deadlines t_k = t_0 + k T, then per tick
//   wake -> ControlCore::tick -> timing -> telemetry ring -> status snapshot -> next deadline.
// Everything it touches is preallocated; it never blocks on its consumers.
#pragma once

#include <atomic>
#include <cstdint>

#include "runtime/control_core.h"
#include "runtime/histogram.h"
#include "runtime/loop_clock.h"
#include "runtime/seqlock.h"
#include "runtime/spsc_ring.h"

namespace armctl {

// A state change or a configuration swap, for the supervisor to log.
struct LoopEvent {
  std::uint64_t tick = 0;
  LoopState state = LoopState::kReady;
  FaultCode fault = FaultCode::kNone;
  bool config_applied = false;
  std::uint32_t config_version = 0;
};

struct LoopCounters {
  std::atomic<std::uint64_t> ticks{0};           // ticks run
  std::atomic<std::uint64_t> overruns{0};        // ticks with latency + exec >= T
  std::atomic<std::uint64_t> missed_periods{0};  // periods skipped after overruns
  std::atomic<std::uint64_t> telemetry_dropped{0};
  std::atomic<std::uint64_t> events_dropped{0};
};

// loop.stall_limit_ms's default [ns].
inline constexpr std::int64_t kDefaultStallLimitNs = 20'000'000;

class PeriodicLoop {
 public:
  // stall_limit_ns: a tick that wakes later than this past its deadline is a fault (kStalled)
  // in that same tick; a tick that ends later than this past its deadline (stalled while
  // running) faults the next one.
  PeriodicLoop(ControlCore& core, LoopClock& clock, std::int64_t period_ns, int overrun_limit,
               SpscRing<TickRecord>& telemetry, SpscRing<LoopEvent>& events,
               std::int64_t stall_limit_ns = kDefaultStallLimitNs);

  // Runs until request_exit(); then writes 0 V once more and returns. Call on the loop thread.
  void run() noexcept;
  // Runs exactly n ticks (tests, warm-up). Returns the last tick index + 1.
  std::uint64_t run_ticks(std::uint64_t n) noexcept;
  void request_exit() noexcept { exit_.store(true, std::memory_order_release); }

  [[nodiscard]] const LoopCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] const TimingHistogram& wake_latency() const noexcept { return latency_; }
  [[nodiscard]] const TimingHistogram& exec_time() const noexcept { return exec_; }
  [[nodiscard]] bool last_record(TickRecord& out) const noexcept { return snapshot_.load(out); }
  [[nodiscard]] std::int64_t start_ns() const noexcept {
    return t0_ns_.load(std::memory_order_acquire);
  }

 private:
  bool one_tick() noexcept;

  ControlCore& core_;
  LoopClock& clock_;
  const std::int64_t period_ns_;
  const int overrun_limit_;
  const std::int64_t stall_limit_ns_;
  SpscRing<TickRecord>& telemetry_;
  SpscRing<LoopEvent>& events_;
  std::atomic<bool> exit_{false};
  LoopCounters counters_;
  TimingHistogram latency_;
  TimingHistogram exec_;
  SeqLock<TickRecord> snapshot_;
  std::atomic<std::int64_t> t0_ns_{0};
  std::uint64_t k_ = 0;
  bool started_ = false;
  int consecutive_overruns_ = 0;
  LoopState last_state_ = LoopState::kReady;
  TickRecord rec_{};
};

}  // namespace armctl
