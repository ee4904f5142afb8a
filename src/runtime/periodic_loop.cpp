#include "runtime/periodic_loop.h"

namespace armctl {

PeriodicLoop::PeriodicLoop(ControlCore& core, LoopClock& clock, std::int64_t period_ns,
                           int overrun_limit, SpscRing<TickRecord>& telemetry,
                           SpscRing<LoopEvent>& events, std::int64_t stall_limit_ns)
    : core_(core),
      clock_(clock),
      period_ns_(period_ns),
      overrun_limit_(overrun_limit),
      stall_limit_ns_(stall_limit_ns),
      telemetry_(telemetry),
      events_(events) {}

namespace {
template <typename T>
void bump(std::atomic<T>& c, T by = 1) noexcept {  // single writer: no locked instruction needed
  c.store(c.load(std::memory_order_relaxed) + by, std::memory_order_relaxed);
}
}  // namespace

bool PeriodicLoop::one_tick() noexcept {
  if (!started_) {
    // Start on the next period boundary from now, so the first sleep is a whole period.
    t0_ns_.store(clock_.now_ns() + period_ns_, std::memory_order_release);
    started_ = true;
  }
  const std::int64_t t0 = t0_ns_.load(std::memory_order_relaxed);
  const std::int64_t deadline = t0 + static_cast<std::int64_t>(k_) * period_ns_;
  clock_.sleep_until_ns(deadline);
  const std::int64_t wake = clock_.now_ns();
  // A wake-up this late means the loop did not run for that long (SIGSTOP, a debugger, a
  // starved CPU): the arm went uncontrolled. Raised before the tick so that this very tick
  // latches the fault and writes 0 V. An overrun alone skips periods and carries on.
  if (wake - deadline > stall_limit_ns_) core_.raise_fault(FaultCode::kStalled);

  // Woken late (a stop): the tick keeps its index, but the arm has moved on for the whole gap
  // under the output the D/A held, and the HAL reads it as it is now.
  const std::uint64_t now_k =
      k_ + (wake > deadline ? static_cast<std::uint64_t>((wake - deadline) / period_ns_) : 0);
  core_.tick(k_, rec_, now_k);

  const std::int64_t end = clock_.now_ns();
  const std::int64_t latency = wake - deadline;  // exactly cyclictest's figure
  latency_.record(latency);
  exec_.record(end - wake);
  rec_.wake_latency_us = static_cast<float>(latency) / 1e3f;
  rec_.exec_us = static_cast<float>(end - wake) / 1e3f;
  if (!telemetry_.push(rec_)) bump(counters_.telemetry_dropped);
  snapshot_.store(rec_);
  if (rec_.state != last_state_ || rec_.config_applied) {
    const LoopEvent ev{rec_.tick, rec_.state, rec_.fault, rec_.config_applied, rec_.config_version};
    if (!events_.push(ev)) bump(counters_.events_dropped);
    last_state_ = rec_.state;
  }
  bump(counters_.ticks);

  // Judged at `end`, the instant the telemetry row's exec_us ends, so that an overrun is exactly
  // a row with latency + exec >= T and a skipped period exactly a tick-number gap after such a
  // row (`armctl report` relies on it). Pushing and publishing after `end` take well under a
  // microsecond; should they ever run past the next deadline, the next tick wakes that late
  // and its own row shows it.
  const DeadlinePlan plan = plan_next_deadline(t0, period_ns_, k_, end);
  if (plan.overrun) {
    bump(counters_.overruns);
    bump(counters_.missed_periods, plan.skipped);
    if (++consecutive_overruns_ >= overrun_limit_) {
      core_.raise_fault(FaultCode::kOverrun);
      consecutive_overruns_ = 0;
    }
  } else {
    consecutive_overruns_ = 0;
  }
  // Stalled inside the tick instead: its output went out late; the next tick faults (after the
  // overrun count, so that the more specific reason wins).
  if (end - deadline > stall_limit_ns_ && rec_.state != LoopState::kFault) {
    core_.raise_fault(FaultCode::kStalled);
  }
  k_ = plan.next_k;
  return true;
}

std::uint64_t PeriodicLoop::run_ticks(std::uint64_t n) noexcept {
  for (std::uint64_t i = 0; i < n; ++i) one_tick();
  return k_;
}

void PeriodicLoop::run() noexcept {
  while (!exit_.load(std::memory_order_acquire)) one_tick();
  core_.zero_outputs();
}

}  // namespace armctl
