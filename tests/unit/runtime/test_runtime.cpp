// The loop machinery: the SPSC ring, deadline arithmetic with an injectable clock, and the
// control core with a fake HAL that fails on the Nth read or write.
#include <gtest/gtest.h>

#include <thread>
#include <vector>

#include "analysis/run_metrics.h"
#include "runtime/control_core.h"
#include "runtime/histogram.h"
#include "runtime/loop_clock.h"
#include "runtime/periodic_loop.h"
#include "runtime/spsc_ring.h"
#include "support/alloc_counter.h"
#include "support/test_support.h"

namespace armctl {
namespace {

// ---- SPSC ring -------------------------------------------------------------------------------

TEST(SpscRing, RejectsCapacityThatIsNotAPowerOfTwo) {
  EXPECT_THROW(SpscRing<int>(3), std::invalid_argument);
  EXPECT_THROW(SpscRing<int>(0), std::invalid_argument);
  EXPECT_NO_THROW(SpscRing<int>(4));
}

TEST(SpscRing, FullAndEmpty) {
  SpscRing<int> r(4);
  int v = 0;
  EXPECT_FALSE(r.pop(v));
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(r.push(i));
  EXPECT_FALSE(r.push(99)) << "a full ring must refuse, not overwrite";
  EXPECT_EQ(r.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(r.pop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(r.pop(v));
}

TEST(SpscRing, WrapsAroundKeepingOrder) {
  SpscRing<int> r(8);
  int next_in = 0, next_out = 0, v = 0;
  for (int round = 0; round < 100; ++round) {  // indices pass the capacity many times
    for (int i = 0; i < 5; ++i) ASSERT_TRUE(r.push(next_in++));
    for (int i = 0; i < 5; ++i) {
      ASSERT_TRUE(r.pop(v));
      ASSERT_EQ(v, next_out++);
    }
  }
  EXPECT_EQ(r.size(), 0u);
}

TEST(SpscRing, TwoThreadStressLosesNothingAndKeepsOrder) {
  SpscRing<std::uint64_t> r(1024);
  constexpr std::uint64_t kN = 300'000;
  std::uint64_t refused = 0;
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kN; ++i) {
      while (!r.push(i)) ++refused;  // retry: here we want every element through
    }
  });
  std::uint64_t expected = 0, v = 0;
  bool in_order = true;
  while (expected < kN) {
    if (r.pop(v)) {
      in_order = in_order && v == expected;
      ++expected;
    }
  }
  producer.join();
  EXPECT_TRUE(in_order);
  EXPECT_EQ(expected, kN);
  EXPECT_FALSE(r.pop(v));
}

TEST(SpscRing, PushAndPopDoNotAllocate) {
  ARMCTL_SKIP_IF_ALLOCATIONS_UNCOUNTED();
  SpscRing<TickRecord> r(16);
  TickRecord rec{}, out{};
  const std::size_t before = test::allocations_on_this_thread();
  for (int i = 0; i < 1000; ++i) {
    (void)r.push(rec);
    (void)r.pop(out);
  }
  EXPECT_EQ(test::allocations_on_this_thread(), before);
}

// ---- Histogram -------------------------------------------------------------------------------

TEST(TimingHistogram, PercentilesFromOneMicrosecondBins) {
  TimingHistogram h;
  for (int i = 0; i < 989; ++i) h.record(3'400);  // 3 us bin
  for (int i = 0; i < 10; ++i) h.record(50'000);  // 50 us bin
  h.record(20'000'000);                           // 20 ms: beyond the bins
  const TimingSummary s = h.summary();
  EXPECT_EQ(s.samples, 1000u);
  EXPECT_DOUBLE_EQ(s.p50_us, 3.0);
  EXPECT_DOUBLE_EQ(s.p99_us, 50.0);   // rank 990 is the first 50 us sample
  EXPECT_DOUBLE_EQ(s.p999_us, 50.0);  // rank 999 is the last one
  EXPECT_DOUBLE_EQ(s.min_us, 3.4);
  EXPECT_DOUBLE_EQ(s.max_us, 20000.0);
  EXPECT_EQ(s.overflow, 1u);
}

// The coarse bins a scope draws: each sample in the bin its edges bound, the overflow in the
// last, nothing lost.
TEST(TimingHistogram, CoarseBinsHoldEverySampleBetweenTheirEdges) {
  TimingHistogram h;
  h.record(1'999);       // 1 us: below 2
  h.record(2'000);       // 2 us: [2, 5)
  h.record(4'999);       // 4 us: [2, 5)
  h.record(99'000);      // 99 us: [50, 100)
  h.record(100'000);     // 100 us: [100, 200)
  h.record(9'999'000);   // 9999 us: [5000, 10000)
  h.record(50'000'000);  // 50 ms: beyond the fine bins, in the last
  const auto c = h.coarse();
  ASSERT_EQ(c.size(), TimingHistogram::kCoarseEdgesUs.size() + 1);
  EXPECT_EQ(c[0], 1u);
  EXPECT_EQ(c[1], 2u);
  EXPECT_EQ(c[5], 1u);
  EXPECT_EQ(c[6], 1u);
  EXPECT_EQ(c[11], 1u);
  EXPECT_EQ(c[12], 1u);
  std::uint64_t total = 0;
  for (const std::uint64_t n : c) total += n;
  EXPECT_EQ(total, 7u);
}

TEST(TimingHistogram, PercentileInTheOverflowReportsTheMaximum) {
  TimingHistogram h;
  for (int i = 0; i < 10; ++i) h.record(12'000'000);
  const TimingSummary s = h.summary();
  EXPECT_DOUBLE_EQ(s.p50_us, 12000.0);
  EXPECT_DOUBLE_EQ(s.p999_us, 12000.0);
}

TEST(TimingHistogram, TheSumSaturatesInsteadOfWrapping) {
  TimingHistogram h;
  const std::int64_t big = std::numeric_limits<std::int64_t>::max() / 2 + 1;
  h.record(big);
  h.record(big);  // the sum would pass int64's maximum
  const TimingSummary s = h.summary();
  EXPECT_GT(s.mean_us, 0.0);
  EXPECT_DOUBLE_EQ(s.mean_us,
                   static_cast<double>(std::numeric_limits<std::int64_t>::max()) / 1e3 / 2.0);
}

// ---- Deadlines -------------------------------------------------------------------------------

TEST(Deadlines, OnTimeGoesToTheNextPeriod) {
  const DeadlinePlan p = plan_next_deadline(1000, 100, 5, 1599);
  EXPECT_FALSE(p.overrun);
  EXPECT_EQ(p.next_k, 6u);
  EXPECT_EQ(p.skipped, 0u);
}

TEST(Deadlines, OverrunSkipsWholePeriodsNeverBursts) {
  // Tick 5 (deadline 1500) ended at 1830: deadlines 1600, 1700, 1800 have passed.
  const DeadlinePlan p = plan_next_deadline(1000, 100, 5, 1830);
  EXPECT_TRUE(p.overrun);
  EXPECT_EQ(p.next_k, 9u);  // 1900: the first deadline still ahead
  EXPECT_EQ(p.skipped, 3u);
  // Ending exactly on the next deadline is an overrun (that deadline cannot be met).
  const DeadlinePlan q = plan_next_deadline(1000, 100, 5, 1600);
  EXPECT_TRUE(q.overrun);
  EXPECT_EQ(q.next_k, 7u);
  EXPECT_EQ(q.skipped, 1u);
}

// A clock that jumps: sleeping to a deadline wakes `latency_ns` after it; the HAL's write
// costs the tick `exec_ns[k]` of work.
class FakeClock final : public LoopClock {
 public:
  std::int64_t now_ns() noexcept override {
    const std::int64_t t = now_;
    now_ += per_read_ns;
    return t;
  }
  void sleep_until_ns(std::int64_t d) noexcept override {
    if (d > now_) now_ = d;
    now_ += latency_ns;
  }
  void work(std::int64_t ns) noexcept { now_ += ns; }
  std::int64_t now_ = 1'000'000'000;
  std::int64_t latency_ns = 5'000;
  std::int64_t per_read_ns = 0;  // time that passes between two clock reads
};

// A HAL that holds the arm at rest at q(0) and fails the Nth read or write (1-based).
class FakeHal final : public Hal {
 public:
  const char* name() const noexcept override { return "fake"; }
  HalStatus read(HalReading& out) noexcept override {
    ++reads;
    out.q = q;
    return reads == fail_read_at ? HalStatus::kReadFailed : HalStatus::kOk;
  }
  HalStatus write(const Eigen::Vector2d& u) noexcept override {
    ++writes;
    last_u = u;
    if (clock) clock->work(exec_ns);
    return writes == fail_write_at ? HalStatus::kWriteFailed : HalStatus::kOk;
  }
  HalStatus write_zero() noexcept override {
    ++zero_writes;
    last_u.setZero();
    if (clock) clock->work(exec_ns);
    return HalStatus::kOk;
  }
  Eigen::Vector2d reference_posture() const noexcept override { return q; }

  Eigen::Vector2d q{M_PI / 4, M_PI / 2};
  Eigen::Vector2d last_u = Eigen::Vector2d::Constant(99.0);
  int reads = 0, writes = 0, zero_writes = 0;
  int fail_read_at = -1, fail_write_at = -1;
  FakeClock* clock = nullptr;
  std::int64_t exec_ns = 10'000;
};

using test::shipped_sim_config;

TEST(ControlCore, ReadFailureFaultsAndWritesZeroInTheSameTick) {
  const auto cfg = shipped_sim_config();
  FakeHal hal;
  hal.fail_read_at = 4;
  ControlCore core(*cfg, hal);
  core.command(Command::kStart);
  TickRecord rec;
  for (std::uint64_t k = 0; k < 3; ++k) {
    core.tick(k, rec);
    ASSERT_EQ(rec.state, LoopState::kRunning);
  }
  EXPECT_NE(hal.last_u.norm(), 0.0) << "running: the controller commands a voltage";
  const int zeros_before = hal.zero_writes;
  core.tick(3, rec);  // the 4th read fails
  EXPECT_EQ(rec.state, LoopState::kFault);
  EXPECT_EQ(rec.fault, FaultCode::kHalRead);
  EXPECT_EQ(core.fault(), FaultCode::kHalRead);
  EXPECT_EQ(hal.zero_writes, zeros_before + 1) << "0 V must be written in the failing tick";
  EXPECT_EQ(hal.last_u.norm(), 0.0);
  EXPECT_STREQ(to_string(core.fault()), "HAL read failed");
  // Latched: more ticks and a start request do not leave Fault; outputs stay at 0 V.
  core.command(Command::kStart);
  for (std::uint64_t k = 4; k < 10; ++k) core.tick(k, rec);
  EXPECT_EQ(core.state(), LoopState::kFault);
  EXPECT_EQ(hal.last_u.norm(), 0.0);
  // Only clear-fault leaves it, to Ready (never straight back to motion).
  core.command(Command::kClearFault);
  core.tick(10, rec);
  EXPECT_EQ(core.state(), LoopState::kReady);
  core.tick(11, rec);
  EXPECT_EQ(rec.state, LoopState::kReady);
  EXPECT_EQ(hal.last_u.norm(), 0.0);
}

TEST(ControlCore, WriteFailureFaultsAndWritesZero) {
  const auto cfg = shipped_sim_config();
  FakeHal hal;
  hal.fail_write_at = 3;
  ControlCore core(*cfg, hal);
  core.command(Command::kStart);
  TickRecord rec;
  core.tick(0, rec);
  core.tick(1, rec);
  ASSERT_EQ(rec.state, LoopState::kRunning);
  const int zeros_before = hal.zero_writes;
  core.tick(2, rec);
  EXPECT_EQ(rec.state, LoopState::kFault);
  EXPECT_EQ(rec.fault, FaultCode::kHalWrite);
  EXPECT_EQ(hal.zero_writes, zeros_before + 1);
  EXPECT_EQ(rec.u[0], 0.0);
  EXPECT_EQ(rec.u[1], 0.0);
}

TEST(ControlCore, EncoderJumpIsAFault) {
  const auto cfg = shipped_sim_config();
  FakeHal hal;
  ControlCore core(*cfg, hal);
  core.command(Command::kStart);
  TickRecord rec;
  core.tick(0, rec);
  core.tick(1, rec);
  hal.q(0) += 0.2;  // 0.2 rad in 1 ms = 200 rad/s, beyond max_joint_speed_rad_s = 30
  core.tick(2, rec);
  EXPECT_EQ(rec.fault, FaultCode::kEncoderJump);
  EXPECT_EQ(hal.last_u.norm(), 0.0);
}

TEST(ControlCore, SkippedPeriodsWidenTheJumpAllowance) {
  const auto cfg = shipped_sim_config();
  FakeHal hal;
  ControlCore core(*cfg, hal);
  core.command(Command::kStart);
  TickRecord rec;
  core.tick(0, rec);
  hal.q(0) += 0.1;  // 0.1 rad over 10 periods = 10 rad/s: physically possible
  core.tick(10, rec);
  EXPECT_EQ(rec.state, LoopState::kRunning) << to_string(rec.fault);
}

// In Ready nothing is driven: a posture beyond the limits is a warning, not a latched fault (a
// fault would re-latch at once after clear-fault). Driven, the same posture faults.
TEST(ControlCore, WorkspaceAndSingularityWarnInReadyAndFaultWhenDriven) {
  const auto cfg = shipped_sim_config();
  {
    FakeHal hal;
    hal.q << M_PI / 4, 0.02;  // nearly stretched: r close to l1 + l2 and det J near 0
    ControlCore core(*cfg, hal);
    TickRecord rec;
    core.tick(0, rec);
    EXPECT_EQ(rec.state, LoopState::kReady);
    EXPECT_EQ(rec.fault, FaultCode::kNone);
    EXPECT_TRUE(rec.warning == FaultCode::kWorkspace || rec.warning == FaultCode::kSingular ||
                rec.warning == FaultCode::kJointLimit);
    core.command(Command::kStart);
    core.tick(1, rec);
    EXPECT_EQ(rec.state, LoopState::kReady) << "start accepted from beyond a limit";
    EXPECT_EQ(hal.last_u.norm(), 0.0);
  }
  {
    Config c = *cfg;
    c.limits.workspace_r_max_m = 0.5;  // let the singular-posture check be the one that trips
    c.limits.q_min_deg(1) = -10;
    FakeHal hal;
    hal.q << M_PI / 4, M_PI / 2;
    ControlCore core(c, hal);
    TickRecord rec;
    core.command(Command::kStart);
    core.tick(0, rec);
    ASSERT_EQ(rec.state, LoopState::kRunning);
    // Towards the stretched posture at 20 rad/s (within the encoder-jump bound).
    std::uint64_t k = 1;
    for (; k < 200 && rec.state != LoopState::kFault; ++k) {
      hal.q(1) = std::max(0.05, hal.q(1) - 0.02);
      core.tick(k, rec);
    }
    EXPECT_EQ(rec.fault, FaultCode::kSingular);
  }
}

TEST(ControlCore, VoltagePolicyFaultRefusesWhatSaturateClips) {
  auto base = shipped_sim_config();
  Config c = *base;
  c.limits.u_max_V << 0.1, 0.1;  // the start transient needs more than this
  FakeHal hal;
  ControlCore clip(c, hal);
  clip.command(Command::kStart);
  TickRecord rec;
  clip.tick(0, rec);
  EXPECT_EQ(rec.state, LoopState::kRunning);
  EXPECT_LE(std::abs(rec.u[0]), 0.1);
  EXPECT_LE(std::abs(rec.u[1]), 0.1);
  EXPECT_NEAR(std::max(std::abs(rec.u[0]), std::abs(rec.u[1])), 0.1, 1e-12);

  c.limits.u_policy = VoltagePolicy::kFault;
  FakeHal hal2;
  ControlCore strict(c, hal2);
  strict.command(Command::kStart);
  strict.tick(0, rec);
  EXPECT_EQ(rec.fault, FaultCode::kVoltageLimit);
  EXPECT_EQ(hal2.last_u.norm(), 0.0);
}

TEST(ControlCore, ReadyWritesZeroAndDoesNotMoveUntilStarted) {
  const auto cfg = shipped_sim_config();
  FakeHal hal;
  ControlCore core(*cfg, hal);
  TickRecord rec;
  for (std::uint64_t k = 0; k < 20; ++k) {
    core.tick(k, rec);
    EXPECT_EQ(rec.state, LoopState::kReady);
  }
  EXPECT_EQ(hal.writes, 0);
  EXPECT_EQ(hal.zero_writes, 20);
}

TEST(ControlCore, ReleaseRampsLinearlyToZeroThenReady) {
  auto base = shipped_sim_config();
  Config c = *base;
  c.run.stop_ramp_s = 0.010;         // 10 ticks
  c.run.stop_time_s = 0.010;         // the controlled stop before it: 10 ticks
  c.limits.encoder_frozen_s = 60.0;  // the fake's encoders never move
  FakeHal hal;
  ControlCore core(c, hal);
  core.command(Command::kStart);
  TickRecord rec;
  std::uint64_t k = 0;
  for (; k < 5; ++k) core.tick(k, rec);
  core.command(Command::kStop);
  for (; k < 40 && core.state() != LoopState::kHolding; ++k) core.tick(k, rec);
  ASSERT_EQ(core.state(), LoopState::kHolding);
  core.tick(k++, rec);
  const Pair u_last = rec.u;
  ASSERT_GT(std::abs(u_last[0]) + std::abs(u_last[1]), 0.0);
  core.command(Command::kRelease);
  std::vector<double> ramp;
  for (const std::uint64_t end = k + 40; k < end && core.state() != LoopState::kReady; ++k) {
    core.tick(k, rec);
    if (rec.state == LoopState::kReleasing) ramp.push_back(rec.u[0]);
  }
  EXPECT_EQ(core.state(), LoopState::kReady);
  ASSERT_EQ(ramp.size(), 10u);
  for (std::size_t i = 0; i < ramp.size(); ++i) {
    EXPECT_NEAR(ramp[i], u_last[0] * (1.0 - static_cast<double>(i) / 10.0), 1e-12);
  }
  EXPECT_EQ(rec.u[0], 0.0);
  EXPECT_EQ(hal.last_u.norm(), 0.0);
}

// A reload while Releasing: a longer ramp continues from the output as it is (never a step
// up), and a lower u_max_V holds from the very tick it is applied.
TEST(ControlCore, AReloadWhileReleasingNeverStepsTheOutputUp) {
  auto base = shipped_sim_config();
  Config c = *base;
  c.run.stop_ramp_s = 0.5;
  c.limits.encoder_frozen_s = 60.0;  // the fake's encoders never move
  FakeHal hal;
  ControlCore core(c, hal);
  core.command(Command::kStart);
  TickRecord rec;
  std::uint64_t k = 0;
  for (; k < 50; ++k) core.tick(k, rec);
  core.command(Command::kStopRelease);
  while (k < 5000 && rec.state != LoopState::kReleasing) core.tick(k++, rec);
  for (int i = 0; i < 200; ++i) core.tick(k++, rec);  // 40 % down the 0.5 s ramp
  ASSERT_EQ(rec.state, LoopState::kReleasing);
  const double before = std::abs(rec.u[0]) + std::abs(rec.u[1]);
  ASSERT_GT(before, 0.0);
  Config longer = c;
  longer.run.stop_ramp_s = 5.0;
  ASSERT_TRUE(core.offer_config(&longer));
  core.tick(k++, rec);
  EXPECT_TRUE(rec.config_applied);
  const double after = std::abs(rec.u[0]) + std::abs(rec.u[1]);
  EXPECT_LE(after, before + 1e-12) << "the output stepped up when the ramp got longer";
  EXPECT_GT(after, 0.9 * before) << "the ramp restarted from its first command";
  (void)core.take_retired();
  Config lower = longer;
  lower.limits.u_max_V = {0.01, 0.01};
  ASSERT_TRUE(core.offer_config(&lower));
  core.tick(k++, rec);
  EXPECT_TRUE(rec.config_applied);
  EXPECT_LE(std::abs(rec.u[0]), 0.01) << "a lower u_max_V did not hold in the tick it came";
  EXPECT_LE(std::abs(rec.u[1]), 0.01);
  (void)core.take_retired();
}

TEST(ControlCore, TickDoesNotAllocateInAnyState) {
  ARMCTL_SKIP_IF_ALLOCATIONS_UNCOUNTED();
  Config c = *shipped_sim_config();
  c.run.approach = ApproachMode::kSmooth;  // the approach is planned and checked in the tick
  c.run.stop_time_s = 0.05;
  c.limits.encoder_frozen_s = 60.0;  // the fake's encoders never move
  FakeHal hal;
  hal.fail_read_at = 1600;
  ControlCore core(c, hal);
  TickRecord rec;
  core.tick(0, rec);  // warm-up
  std::vector<LoopState> seen;
  seen.reserve(8);
  const std::size_t before = test::allocations_on_this_thread();
  core.command(Command::kStart);
  const auto run = [&](std::uint64_t from, std::uint64_t to) {
    for (std::uint64_t k = from; k < to; ++k) {
      core.tick(k, rec);
      if (seen.size() < 8 && (seen.empty() || seen.back() != rec.state)) seen.push_back(rec.state);
    }
  };
  run(1, 800);  // Approaching (the fake's tip is 16 cm from the circle's start)
  core.command(Command::kStop);
  run(800, 1000);  // Stopping, Holding
  core.command(Command::kRelease);
  run(1000, 1700);  // Releasing, Ready, then Fault (the read failure)
  core.command(Command::kClearFault);
  core.tick(1700, rec);
  EXPECT_EQ(test::allocations_on_this_thread(), before);
  EXPECT_EQ(seen, (std::vector<LoopState>{LoopState::kApproaching, LoopState::kStopping,
                                          LoopState::kHolding, LoopState::kReleasing,
                                          LoopState::kReady, LoopState::kFault}));
}

// ---- The periodic loop with an injected clock ---------------------------------------------

TEST(PeriodicLoop, MeasuresLatencyAndExecutionLikeCyclictest) {
  const auto cfg = shipped_sim_config();
  FakeHal hal;
  FakeClock clock;
  hal.clock = &clock;
  clock.latency_ns = 7'000;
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
  FakeHal hal;
  FakeClock clock;
  hal.clock = &clock;
  clock.latency_ns = 1'000;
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
  FakeHal hal;
  FakeClock clock;
  hal.clock = &clock;
  clock.latency_ns = 3'000;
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
  FakeHal hal;
  FakeClock clock;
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
  FakeHal hal;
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
