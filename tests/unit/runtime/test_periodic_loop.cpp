// The periodic loop on a fake clock: latency and execution time, overruns and skipped periods,
// the telemetry ring, and the configuration swap at a tick's start.
#include <gtest/gtest.h>

#include <vector>

#include "analysis/run_metrics.h"
#include "runtime/control_core.h"
#include "runtime/periodic_loop.h"
#include "runtime/spsc_ring.h"
#include "support/fake_clock.h"
#include "support/fake_hal.h"
#include "support/test_support.h"

namespace armctl {
namespace {

using test::shipped_sim_config;

TEST(PeriodicLoop, MeasuresLatencyAndExecutionLikeCyclictest) {
  const auto cfg = shipped_sim_config();
  test::FakeHal hal;
  test::FakeClock clock(1'000'000'000, 7'000);
  hal.clock = &clock;
  hal.exec_ns = 12'000;
  ControlCore core(*cfg, hal);
  SpscRing<TickRecord> ring(1024);
  SpscRing<LoopEvent> events(64);
  PeriodicLoop loop(core, clock, 1'000'000, 3, ring, events);
  EXPECT_EQ(loop.run_ticks(100), 100u);
  const TimingSummary lat = loop.wake_latency().summary();
  const TimingSummary ex = loop.exec_time().summary();
  EXPECT_EQ(lat.samples, 100u);
  EXPECT_DOUBLE_EQ(lat.p50_us, 7.0);
  EXPECT_DOUBLE_EQ(lat.max_us, 7.0);
  EXPECT_DOUBLE_EQ(ex.p99_us, 12.0);
  EXPECT_EQ(loop.counters().overruns.load(), 0u);
  EXPECT_EQ(ring.size(), 100u);
  TickRecord r;
  ASSERT_TRUE(ring.pop(r));
  EXPECT_EQ(r.tick, 0u);
  EXPECT_FLOAT_EQ(r.wake_latency_us, 7.0f);
}

TEST(PeriodicLoop, OverrunsSkipPeriodsAndTheLimitFaults) {
  const auto cfg = shipped_sim_config();
  test::FakeHal hal;
  test::FakeClock clock(1'000'000'000, 1'000);
  hal.clock = &clock;
  ControlCore core(*cfg, hal);
  core.command(Command::kStart);
  SpscRing<TickRecord> ring(1024);
  SpscRing<LoopEvent> events(64);
  PeriodicLoop loop(core, clock, 1'000'000, 3, ring, events);
  hal.exec_ns = 10'000;
  loop.run_ticks(10);
  ASSERT_EQ(loop.counters().overruns.load(), 0u);
  hal.exec_ns = 2'500'000;  // each tick now takes 2.5 periods
  loop.run_ticks(2);
  EXPECT_EQ(loop.counters().overruns.load(), 2u);
  EXPECT_EQ(loop.counters().missed_periods.load(), 4u);  // 2 whole periods skipped per overrun
  EXPECT_EQ(core.state(), LoopState::kRunning) << "two overruns are below the limit of 3";
  loop.run_ticks(1);  // third consecutive overrun: fault raised, latched on the next tick
  loop.run_ticks(1);
  EXPECT_EQ(core.state(), LoopState::kFault);
  EXPECT_EQ(core.fault(), FaultCode::kOverrun);
  EXPECT_EQ(hal.last_u.norm(), 0.0);
  // Tick indices in the ring jump over the skipped periods, never repeat.
  TickRecord r, prev{};
  bool first = true, increasing = true;
  while (ring.pop(r)) {
    if (!first) increasing = increasing && r.tick > prev.tick;
    prev = r;
    first = false;
  }
  EXPECT_TRUE(increasing);
  LoopEvent ev;
  bool saw_fault = false;
  while (events.pop(ev)) saw_fault = saw_fault || ev.state == LoopState::kFault;
  EXPECT_TRUE(saw_fault);
}

// `armctl report` counts the daemon's overruns and missed periods from the CSV alone: a row
// with latency + exec >= T, and the tick-number gap right after it. That holds only if the loop
// judges the overrun at the instant its exec_us ends, not at a later clock read.
TEST(PeriodicLoop, TelemetryRowsShowEveryOverrunAndEveryMissedPeriod) {
  const auto cfg = shipped_sim_config();
  test::FakeHal hal;
  test::FakeClock clock(1'000'000'000, 3'000);
  hal.clock = &clock;
  clock.per_read_ns = 2'000;  // so that "end" and any later clock read differ
  ControlCore core(*cfg, hal);
  core.command(Command::kStart);
  SpscRing<TickRecord> ring(1024);
  SpscRing<LoopEvent> events(1024);
  PeriodicLoop loop(core, clock, 1'000'000, 1000, ring, events);
  // Latency + exec sweeps [T - 8 us, T + 4 us] in 1 us steps, with a 2.7 T tick now and then.
  for (int i = 0; i < 400; ++i) {
    hal.exec_ns = i % 37 == 5 ? 2'700'000 : 985'000 + 1'000 * (i % 13);
    loop.run_ticks(1);
  }
  hal.exec_ns = 10'000;  // the last tick skips nothing: no gap goes unseen
  loop.run_ticks(1);
  std::vector<TickRecord> rows;
  TickRecord r;
  while (ring.pop(r)) rows.push_back(r);
  ASSERT_EQ(rows.size(), 401u);
  RunMetricsOptions mo;
  mo.settle_s = 0.0;
  mo.period_s = 1e-3;
  mo.timing_columns = true;
  const RunMetrics m = compute_run_metrics(rows, mo);
  const std::uint64_t overruns = loop.counters().overruns.load();
  ASSERT_GT(overruns, 50u);
  ASSERT_LT(overruns, 350u);
  EXPECT_EQ(m.overrun_rows, overruns);
  EXPECT_EQ(m.missing_after_overrun, loop.counters().missed_periods.load());
  EXPECT_GT(m.missing_after_overrun, 0u);
  EXPECT_EQ(m.missing_other, 0u);
}

TEST(PeriodicLoop, FullTelemetryRingDropsAndCountsNeverBlocks) {
  const auto cfg = shipped_sim_config();
  test::FakeHal hal;
  test::FakeClock clock(1'000'000'000, 5'000);
  ControlCore core(*cfg, hal);
  SpscRing<TickRecord> ring(8);
  SpscRing<LoopEvent> events(64);
  PeriodicLoop loop(core, clock, 1'000'000, 3, ring, events);
  loop.run_ticks(20);
  EXPECT_EQ(loop.counters().telemetry_dropped.load(), 12u);
  EXPECT_EQ(loop.counters().ticks.load(), 20u);
}

TEST(PeriodicLoop, ConfigurationSwapIsTakenAtTheStartOfATick) {
  const auto cfg = shipped_sim_config();
  Config next = *cfg;
  next.controller.synthetic_velocity.ki << 16.0, 16.0;
  test::FakeHal hal;
  ControlCore core(*cfg, hal);
  core.command(Command::kStart);
  TickRecord rec;
  for (std::uint64_t k = 0; k < 50; ++k) core.tick(k, rec);
  ASSERT_TRUE(core.offer_config(&next));
  EXPECT_FALSE(core.offer_config(&next)) << "one swap at a time";
  EXPECT_EQ(core.take_retired(), nullptr);
  core.tick(50, rec);
  EXPECT_TRUE(rec.config_applied);
  EXPECT_EQ(core.applied_tick(), 50u);
  EXPECT_EQ(core.config_version(), 2u);
  EXPECT_EQ(&core.config(), &next);
  EXPECT_EQ(core.take_retired(), cfg.get()) << "the old configuration comes back to be freed";
  EXPECT_EQ(rec.state, LoopState::kRunning);
}

}  // namespace
}  // namespace armctl
