// A stalled loop (a SIGSTOP, a tick stopped mid-write) through PeriodicLoop on a fake clock:
// beyond loop.stall_limit_ms the tick that wakes faults at 0 V, the periods the stall took are
// skipped, and the arm moved under the held voltage meanwhile.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "runtime/control_core.h"
#include "runtime/periodic_loop.h"
#include "support/alloc_counter.h"
#include "support/fake_clock.h"
#include "support/fake_hal.h"
#include "support/sim_faults.h"
#include "support/sim_loop.h"

namespace armctl {
namespace {

using test::fi_config;

// The sim backend started under PeriodicLoop on a fake clock whose every wake-up is 3 us late.
struct StallBench : test::SimLoop {
  explicit StallBench(std::int64_t stall_limit_ns)
      : SimLoop(fi_config("[]"), 4096, 64, stall_limit_ns, test::FakeClock(5'000'000'000, 3'000)) {}
};

struct FiLoopRun {
  std::vector<TickRecord> recs;
  std::uint64_t missed = 0;
  std::uint64_t dropped = 0;
  std::size_t allocations = 0;
  FaultCode fault = FaultCode::kNone;
};

// 1000 ticks Running, then one wake-up `stall_ns` late, then 200 more ticks.
FiLoopRun fi_stall_run(std::int64_t stall_ns, std::int64_t stall_limit_ns) {
  StallBench b(stall_limit_ns);
  b.loop.run_ticks(1);  // warm-up
  const std::size_t before = test::allocations_on_this_thread();
  b.loop.run_ticks(999);
  b.clock.stall_ns = stall_ns;
  b.loop.run_ticks(201);
  FiLoopRun run;
  run.allocations = test::allocations_on_this_thread() - before;
  run.missed = b.loop.counters().missed_periods.load();
  run.dropped = b.loop.counters().telemetry_dropped.load();
  run.fault = b.core.fault();
  TickRecord r;
  while (b.telemetry.pop(r)) run.recs.push_back(r);
  return run;
}

TEST(FaultInjection, StallBeyondTheLimitFaultsInTheTickThatWakes) {
  const FiLoopRun run = fi_stall_run(50'000'000, kDefaultStallLimitNs);  // SIGSTOP for 50 ms
  ASSERT_EQ(run.recs.size(), 1201u) << "one record per tick run, none lost";
  EXPECT_EQ(run.dropped, 0u);
  EXPECT_EQ(run.allocations, 0u);
  EXPECT_EQ(run.fault, FaultCode::kStalled);
  // Ticks 0..999 on time, then the tick due at 1000 wakes 50 ms late and faults at once.
  for (std::size_t i = 0; i < 1000; ++i) {
    ASSERT_EQ(run.recs[i].tick, i);
    ASSERT_EQ(run.recs[i].state, LoopState::kRunning) << i;
  }
  const TickRecord& f = run.recs[1000];
  EXPECT_EQ(f.tick, 1000u);
  EXPECT_EQ(f.state, LoopState::kFault);
  EXPECT_EQ(f.fault, FaultCode::kStalled);
  EXPECT_EQ(f.u[0], 0.0);
  EXPECT_EQ(f.u[1], 0.0);
  EXPECT_GE(f.wake_latency_us, 50'000.0f);
  // Then the periods the stall took are skipped (never a burst), and the fault stays latched.
  EXPECT_EQ(run.missed, 50u);
  EXPECT_EQ(run.recs[1001].tick, 1051u);
  for (std::size_t i = 1001; i < run.recs.size(); ++i) {
    EXPECT_EQ(run.recs[i].tick, run.recs[i - 1].tick + 1 + (i == 1001 ? 50 : 0));
    EXPECT_EQ(run.recs[i].state, LoopState::kFault);
    EXPECT_EQ(run.recs[i].u[0], 0.0);
  }
  EXPECT_STREQ(to_string(FaultCode::kStalled), "loop stalled beyond loop.stall_limit_ms");
}

TEST(FaultInjection, StallBelowTheLimitIsOnlyAnOverrun) {
  const FiLoopRun run = fi_stall_run(15'000'000, kDefaultStallLimitNs);
  EXPECT_EQ(run.fault, FaultCode::kNone);
  EXPECT_EQ(run.missed, 15u);
  EXPECT_EQ(run.recs.back().state, LoopState::kRunning);
}

TEST(FaultInjection, StallLimitIsTheConfiguredOne) {
  // The e2e tests raise loop.stall_limit_ms to 1000 on noisy machines: 50 ms is then no fault.
  EXPECT_EQ(fi_stall_run(50'000'000, 1'000'000'000).fault, FaultCode::kNone);
  EXPECT_EQ(fi_stall_run(6'000'000, 5'000'000).fault, FaultCode::kStalled);
}

// During a stop of the loop the D/A holds its last command (as the Sensoray card does) and the
// arm moves under it: the tick that wakes late reads the arm where it is at the wake-up, after
// the whole gap under the held u, and never replays the gap at 0 V after the fault.
TEST(FaultInjection, AStallMovesTheArmUnderTheHeldVoltageBeforeTheLateTick) {
  StallBench b(kDefaultStallLimitNs);
  b.loop.run_ticks(1000);  // ticks 0..999: the plant stands at 999 T under tick 999's command
  TickRecord last;
  while (b.telemetry.pop(last)) {
  }
  ASSERT_EQ(last.tick, 999u);
  ASSERT_EQ(last.state, LoopState::kRunning);
  const Vec2 held(last.u[0], last.u[1]);
  ASSERT_GT(held.cwiseAbs().maxCoeff(), 0.05) << "a held command that moves the arm";
  // The tick due at 1000 wakes 50 ms (+3 us) late, at period 1050: 51 periods under `held`.
  SimPlant under_held = b.hal.plant(), at_zero = b.hal.plant();
  for (int i = 0; i < 51; ++i) {
    under_held.step(held);
    at_zero.step(Vec2::Zero());
  }
  HalReading want, zero_u;
  under_held.measure(want);
  at_zero.measure(zero_u);
  const double delta = 2.0 * M_PI / 2000;
  ASSERT_GT((want.q - zero_u.q).cwiseAbs().maxCoeff(), 2 * delta) << "the held u must matter";
  b.clock.stall_ns = 50'000'000;
  b.loop.run_ticks(2);
  TickRecord f;
  ASSERT_TRUE(b.telemetry.pop(f));
  EXPECT_EQ(f.tick, 1000u) << "the late tick keeps its index";
  EXPECT_EQ(f.fault, FaultCode::kStalled);
  EXPECT_EQ(f.q[0], want.q(0));
  EXPECT_EQ(f.q[1], want.q(1));
  EXPECT_EQ(b.hal.plant().applied_u(), Vec2::Zero()) << "0 V from the fault tick on";
  TickRecord after;
  ASSERT_TRUE(b.telemetry.pop(after));
  EXPECT_EQ(after.tick, 1051u);
  // From the wake-up on at 0 V: one period more, not the gap again.
  at_zero = under_held;
  at_zero.step(Vec2::Zero());
  HalReading next;
  at_zero.measure(next);
  EXPECT_EQ(after.q[0], next.q(0));
  EXPECT_EQ(after.q[1], next.q(1));
}

// A HAL whose one write takes 50 ms (stopped mid-tick): that tick's output went out late, so
// the next tick faults, on time.
TEST(FaultInjection, StallInsideATickFaultsTheNextTick) {
  const auto cfg = fi_config("[]");
  test::FakeClock clock(5'000'000'000, 3'000);
  test::FakeHal hal;
  hal.clock = &clock;
  hal.slow_write_at = 100;
  hal.slow_write_ns = 50'000'000;
  ControlCore core(*cfg, hal);
  core.command(Command::kStart);
  SpscRing<TickRecord> ring(1024);
  SpscRing<LoopEvent> events(64);
  PeriodicLoop loop(core, clock, 1'000'000, 3, ring, events);
  loop.run_ticks(102);
  std::vector<TickRecord> recs;
  TickRecord r;
  while (ring.pop(r)) recs.push_back(r);
  ASSERT_EQ(recs.size(), 102u);
  EXPECT_EQ(recs[99].state, LoopState::kRunning) << "the tick that stalled ran to its end";
  EXPECT_EQ(recs[100].state, LoopState::kFault);
  EXPECT_EQ(recs[100].fault, FaultCode::kStalled);
  EXPECT_EQ(recs[100].u[0], 0.0);
  EXPECT_EQ(recs[100].tick, recs[99].tick + 51);
}

}  // namespace
}  // namespace armctl
