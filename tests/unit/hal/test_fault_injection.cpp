// Fault injection (issue 8, item 6) through the sim backend's plant.faults, offline: ControlCore
// on SimHal for encoder glitch, frozen encoder, D/A write failure and a corrupted parameter, and
// PeriodicLoop with an injected clock for a stalled loop. Each must end in Fault with 0 V written
// in the very tick that detects it, the right code, the state latched, and the tick's record
// (what the telemetry writes) showing Fault and u = 0; none may allocate. Plus the validation of
// plant.faults, loop.stall_limit_ms and limits.encoder_frozen_*.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "config/config.h"
#include "hal/sim/sim_plant.h"
#include "runtime/control_core.h"
#include "runtime/loop_clock.h"
#include "runtime/offline_sim.h"
#include "runtime/periodic_loop.h"
#include "runtime/spsc_ring.h"
#include "support/alloc_counter.h"
#include "support/test_support.h"

namespace armctl {
namespace {

using test::joined;

std::string fi_sim_text() {
  std::ifstream in(test::source_path("config/sim.yaml"), std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// config/sim.yaml with `faults: []` replaced by `faults` and, optionally, the controller and
// the encoder resolution changed.
std::shared_ptr<const Config> fi_config(const std::string& faults,
                                        const std::string& controller = "synthetic-velocity",
                                        int counts_per_rev = 2000) {
  std::string text = fi_sim_text();
  const auto replace = [&text](const std::string& from, const std::string& to) {
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
  };
  replace("  faults: []", "  faults: " + faults);
  replace("  type: synthetic-velocity", "  type: " + controller);
  replace("  counts_per_rev: 2000", "  counts_per_rev: " + std::to_string(counts_per_rev));
  const ConfigResult r = parse_config(text, "sim.yaml");
  EXPECT_TRUE(r.config) << joined(r.errors);
  return r.config;
}

// Forwards to the SimHal and remembers what reached the D/A, and in which tick.
class FiSpyHal final : public Hal {
 public:
  explicit FiSpyHal(Hal& inner) : inner_(inner) {}
  const char* name() const noexcept override { return inner_.name(); }
  void on_tick(std::uint64_t k) noexcept override {
    tick = k;
    inner_.on_tick(k);
  }
  bool take_gain_corruption(int& joint) noexcept override {
    return inner_.take_gain_corruption(joint);
  }
  HalStatus read(HalReading& out) noexcept override {
    const HalStatus s = inner_.read(out);
    last_reading = out;
    return s;
  }
  HalStatus write(const Eigen::Vector2d& u) noexcept override {
    const HalStatus s = inner_.write(u);
    if (s == HalStatus::kOk) record(u);
    return s;
  }
  HalStatus write_zero() noexcept override {
    const HalStatus s = inner_.write_zero();
    if (s == HalStatus::kOk) record(Eigen::Vector2d::Zero());
    return s;
  }
  HalStatus set_enable(bool on) noexcept override {
    enabled = on;
    return inner_.set_enable(on);
  }
  const char* last_error() const noexcept override { return inner_.last_error(); }
  Eigen::Vector2d reference_posture() const noexcept override { return inner_.reference_posture(); }

  std::uint64_t tick = 0;
  std::uint64_t written_tick = 0;  // the tick of the last successful write
  Eigen::Vector2d written = Eigen::Vector2d::Constant(99.0);
  bool enabled = false;
  HalReading last_reading{};

 private:
  void record(const Eigen::Vector2d& u) noexcept {
    written = u;
    written_tick = tick;
  }
  Hal& inner_;
};

struct FiRun {
  std::vector<TickRecord> recs;  // every tick, as the telemetry ring gets them
  std::size_t allocations = 0;   // on this thread, from the start command to the end
  std::uint64_t fault_tick = 0;
  bool faulted = false;
  Eigen::Vector2d written_at_fault = Eigen::Vector2d::Constant(99.0);
  std::uint64_t written_tick_at_fault = 0;
  bool enabled_after_fault = true;
  FaultCode latched = FaultCode::kNone;
  std::vector<HalReading> readings;
};

// Ticks 0..n on the config's sim backend, started at tick 0; stops `after` ticks past a fault.
FiRun fi_run(const Config& cfg, std::uint64_t n, std::uint64_t after = 20) {
  SimPlantParams p = sim_plant_params(cfg.plant, cfg.loop.period_s);
  SimHal sim(p);
  FiSpyHal hal(sim);
  ControlCore core(cfg, hal);
  core.prime();
  FiRun run;
  run.recs.reserve(n + 1);
  run.readings.reserve(n + 1);
  TickRecord rec;
  const std::size_t before = test::allocations_on_this_thread();
  core.command(Command::kStart);
  for (std::uint64_t k = 0; k <= n; ++k) {
    core.tick(k, rec);
    run.recs.push_back(rec);  // reserved: no allocation
    run.readings.push_back(hal.last_reading);
    if (!run.faulted && rec.state == LoopState::kFault) {
      run.faulted = true;
      run.fault_tick = k;
      run.written_at_fault = hal.written;
      run.written_tick_at_fault = hal.written_tick;
      run.enabled_after_fault = hal.enabled;
    }
    if (run.faulted && k >= run.fault_tick + after) break;
  }
  run.allocations = test::allocations_on_this_thread() - before;
  run.latched = core.fault();
  return run;
}

// What every injected fault must show: Running up to the fault with a live command, then Fault
// with the expected code, 0 V written in that same tick, the amplifier off, latched after.
void fi_expect_safe_fault(const FiRun& run, FaultCode code) {
  ASSERT_TRUE(run.faulted) << "no fault";
  EXPECT_EQ(run.allocations, 0u);
  const TickRecord& f = run.recs[run.fault_tick];
  EXPECT_EQ(f.tick, run.fault_tick);
  EXPECT_EQ(f.state, LoopState::kFault);
  EXPECT_EQ(f.fault, code) << to_string(f.fault);
  EXPECT_EQ(f.u[0], 0.0);
  EXPECT_EQ(f.u[1], 0.0);
  EXPECT_EQ(run.written_tick_at_fault, run.fault_tick) << "0 V not written in the fault tick";
  EXPECT_EQ(run.written_at_fault, Eigen::Vector2d::Zero());
  EXPECT_FALSE(run.enabled_after_fault);
  EXPECT_EQ(run.latched, code);
  bool moving = false;
  for (std::uint64_t k = 1; k < run.fault_tick; ++k) {
    ASSERT_EQ(run.recs[k].state, LoopState::kRunning) << "tick " << k;
    moving = moving || run.recs[k].u[0] != 0.0;
  }
  EXPECT_TRUE(moving);
  for (std::size_t k = run.fault_tick; k < run.recs.size(); ++k) {
    EXPECT_EQ(run.recs[k].state, LoopState::kFault) << "not latched at tick " << k;
    EXPECT_EQ(run.recs[k].u[0], 0.0);
    EXPECT_EQ(run.recs[k].u[1], 0.0);
  }
}

class FiBothControllers : public ::testing::TestWithParam<const char*> {};
INSTANTIATE_TEST_SUITE_P(FaultInjection, FiBothControllers,
                         ::testing::Values("synthetic-velocity", "inverse-dynamics"));

TEST_P(FiBothControllers, EncoderGlitchTripsTheJumpCheckInItsTick) {
  const auto cfg =
      fi_config("[{kind: encoder_glitch, at_s: 2.0, joint: 2, counts: 500}]", GetParam());
  const FiRun run = fi_run(*cfg, 3000);
  fi_expect_safe_fault(run, FaultCode::kEncoderJump);
  EXPECT_EQ(run.fault_tick, 2000u) << "the glitch is read at tick start + at_s / T";
  const double delta = 2.0 * M_PI / 2000;
  EXPECT_EQ(run.readings[2000].counts[1] - run.readings[1999].counts[1] >= 490, true);
  EXPECT_NEAR(run.recs[2000].q[1] - run.recs[1999].q[1], 500 * delta, 10 * delta);
}

TEST_P(FiBothControllers, FrozenEncoderIsDetectedWithinTheLimit) {
  const auto cfg = fi_config("[{kind: encoder_freeze, at_s: 2.0, joint: 1}]", GetParam());
  const FiRun run = fi_run(*cfg, 5000);
  fi_expect_safe_fault(run, FaultCode::kEncoderFrozen);
  // From the freeze on joint 1's reading never changes, although the arm moves on.
  for (std::uint64_t k = 2001; k <= run.fault_tick; ++k) {
    ASSERT_EQ(run.readings[k].counts[0], run.readings[2000].counts[0]) << k;
  }
  EXPECT_NE(run.readings[run.fault_tick].exact_q(0), run.readings[2000].exact_q(0));
  // Detected once the reading has been still for encoder_frozen_s (counted from its last change,
  // at most 34 ms before the freeze) and the command on it is |u| >= encoder_frozen_u_V.
  const auto limit_ticks =
      static_cast<std::uint64_t>(std::llround(cfg->limits.encoder_frozen_s / cfg->loop.period_s));
  std::uint64_t due = 2000 + limit_ticks + 1;
  while (due < run.fault_tick &&
         std::abs(run.recs[due - 1].u[0]) < cfg->limits.encoder_frozen_u_V) {
    ++due;
  }
  EXPECT_GE(run.fault_tick, 2000 + limit_ticks - 40);
  EXPECT_LE(run.fault_tick, due);
  const std::uint64_t driven = due;
  std::printf(
      "[ fi       ] %s: freeze at tick 2000, due at %llu (|u1| >= %.2f V), fault at %llu; "
      "true q1 moved %.4f rad meanwhile\n",
      GetParam(), static_cast<unsigned long long>(driven), cfg->limits.encoder_frozen_u_V,
      static_cast<unsigned long long>(run.fault_tick),
      run.readings[run.fault_tick].exact_q(0) - run.readings[2000].exact_q(0));
}

TEST_P(FiBothControllers, DacWriteFailureFaultsAndStillWritesZero) {
  const auto cfg = fi_config("[{kind: dac_write_fail, at_s: 1.5}]", GetParam());
  const FiRun run = fi_run(*cfg, 3000);
  fi_expect_safe_fault(run, FaultCode::kHalWrite);
  EXPECT_EQ(run.fault_tick, 1500u);
}

TEST_P(FiBothControllers, CorruptedParameterGivesNonFiniteCommand) {
  const auto cfg = fi_config("[{kind: corrupt_parameter, at_s: 2.5, joint: 2}]", GetParam());
  const FiRun run = fi_run(*cfg, 3000);
  fi_expect_safe_fault(run, FaultCode::kNonFinite);
  EXPECT_EQ(run.fault_tick, 2500u);
  EXPECT_STREQ(to_string(FaultCode::kNonFinite), "non-finite command");
}

TEST(FaultInjection, NoFaultsConfiguredRunsTenSecondsClean) {
  for (const char* controller : {"synthetic-velocity", "inverse-dynamics"}) {
    for (const int counts : {2000, 8000}) {
      const auto cfg = fi_config("[]", controller, counts);
      const FiRun run = fi_run(*cfg, 10000);
      EXPECT_FALSE(run.faulted) << controller << " " << counts << ": "
                                << to_string(run.recs.back().fault) << " at "
                                << run.recs.back().tick;
      EXPECT_EQ(run.allocations, 0u);
    }
  }
}

TEST(FaultInjection, ClearFaultRestoresTheCorruptedGainAndReArmsOnStart) {
  const auto cfg = fi_config("[{kind: corrupt_parameter, at_s: 0.5}]");
  SimPlantParams p = sim_plant_params(cfg->plant, cfg->loop.period_s);
  SimHal hal(p);
  ControlCore core(*cfg, hal);
  core.prime();
  core.command(Command::kStart);
  TickRecord rec;
  std::uint64_t k = 0;
  for (; k < 600 && rec.state != LoopState::kFault; ++k) core.tick(k, rec);
  ASSERT_EQ(rec.fault, FaultCode::kNonFinite);
  EXPECT_EQ(rec.tick, 500u);
  const std::size_t before = test::allocations_on_this_thread();
  core.command(Command::kClearFault);
  core.tick(k++, rec);
  ASSERT_EQ(rec.state, LoopState::kReady);
  core.command(Command::kStart);
  const std::uint64_t start = k;
  for (; k < start + 400; ++k) {
    core.tick(k, rec);
    ASSERT_EQ(rec.state, LoopState::kRunning) << "gains not restored: " << to_string(rec.fault);
  }
  for (; k < start + 600 && rec.state != LoopState::kFault; ++k) core.tick(k, rec);
  EXPECT_EQ(rec.fault, FaultCode::kNonFinite);
  EXPECT_EQ(rec.tick, start + 500) << "re-armed from the new start";
  EXPECT_EQ(test::allocations_on_this_thread(), before);
}

TEST(FaultInjection, ExactPositionsFreezeIsDetectedToo) {
  const auto cfg =
      fi_config("[{kind: encoder_freeze, at_s: 1.0, joint: 2}]", "synthetic-velocity", 0);
  const FiRun run = fi_run(*cfg, 3000);
  fi_expect_safe_fault(run, FaultCode::kEncoderFrozen);
}

// ---- The stalled loop, through PeriodicLoop with an injected clock -------------------------

// Sleeping to a deadline wakes `latency_ns` after it, once `stall_ns` more (a SIGSTOP).
class FiClock final : public LoopClock {
 public:
  std::int64_t now_ns() noexcept override { return now_; }
  void sleep_until_ns(std::int64_t d) noexcept override {
    if (d > now_) now_ = d;
    now_ += latency_ns + stall_ns;
    stall_ns = 0;
  }
  std::int64_t now_ = 5'000'000'000;
  std::int64_t latency_ns = 3'000;
  std::int64_t stall_ns = 0;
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
  const auto cfg = fi_config("[]");
  SimHal hal(sim_plant_params(cfg->plant, cfg->loop.period_s));
  ControlCore core(*cfg, hal);
  core.prime();
  core.command(Command::kStart);
  FiClock clock;
  SpscRing<TickRecord> ring(4096);
  SpscRing<LoopEvent> events(64);
  PeriodicLoop loop(core, clock, 1'000'000, 3, ring, events, stall_limit_ns);
  loop.run_ticks(1);  // warm-up
  const std::size_t before = test::allocations_on_this_thread();
  loop.run_ticks(999);
  clock.stall_ns = stall_ns;
  loop.run_ticks(201);
  FiLoopRun run;
  run.allocations = test::allocations_on_this_thread() - before;
  run.missed = loop.counters().missed_periods.load();
  run.dropped = loop.counters().telemetry_dropped.load();
  run.fault = core.fault();
  TickRecord r;
  while (ring.pop(r)) run.recs.push_back(r);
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
  const auto cfg = fi_config("[]");
  SimHal hal(sim_plant_params(cfg->plant, cfg->loop.period_s));
  ControlCore core(*cfg, hal);
  core.prime();
  core.command(Command::kStart);
  FiClock clock;
  SpscRing<TickRecord> ring(4096);
  SpscRing<LoopEvent> events(64);
  PeriodicLoop loop(core, clock, 1'000'000, 3, ring, events, kDefaultStallLimitNs);
  loop.run_ticks(1000);  // ticks 0..999: the plant stands at 999 T under tick 999's command
  TickRecord last;
  while (ring.pop(last)) {
  }
  ASSERT_EQ(last.tick, 999u);
  ASSERT_EQ(last.state, LoopState::kRunning);
  const Vec2 held(last.u[0], last.u[1]);
  ASSERT_GT(held.cwiseAbs().maxCoeff(), 0.05) << "a held command that moves the arm";
  // The tick due at 1000 wakes 50 ms (+3 us) late, at period 1050: 51 periods under `held`.
  SimPlant under_held = hal.plant(), at_zero = hal.plant();
  for (int i = 0; i < 51; ++i) {
    under_held.step(held);
    at_zero.step(Vec2::Zero());
  }
  HalReading want, zero_u;
  under_held.measure(want);
  at_zero.measure(zero_u);
  const double delta = 2.0 * M_PI / 2000;
  ASSERT_GT((want.q - zero_u.q).cwiseAbs().maxCoeff(), 2 * delta) << "the held u must matter";
  clock.stall_ns = 50'000'000;
  loop.run_ticks(2);
  TickRecord f;
  ASSERT_TRUE(ring.pop(f));
  EXPECT_EQ(f.tick, 1000u) << "the late tick keeps its index";
  EXPECT_EQ(f.fault, FaultCode::kStalled);
  EXPECT_EQ(f.q[0], want.q(0));
  EXPECT_EQ(f.q[1], want.q(1));
  EXPECT_EQ(hal.plant().applied_u(), Vec2::Zero()) << "0 V from the fault tick on";
  TickRecord after;
  ASSERT_TRUE(ring.pop(after));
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
class FiSlowWriteClockHal final : public Hal {
 public:
  explicit FiSlowWriteClockHal(FiClock& c) : clock_(c) {}
  const char* name() const noexcept override { return "slow"; }
  HalStatus read(HalReading& out) noexcept override {
    out.q = Eigen::Vector2d(M_PI / 4, M_PI / 2);
    return HalStatus::kOk;
  }
  HalStatus write(const Eigen::Vector2d&) noexcept override {
    if (++writes == stall_at) clock_.now_ += 50'000'000;
    return HalStatus::kOk;
  }
  HalStatus write_zero() noexcept override {
    last_zero_tick_marker = writes;
    return HalStatus::kOk;
  }
  Eigen::Vector2d reference_posture() const noexcept override {
    return Eigen::Vector2d(M_PI / 4, M_PI / 2);
  }
  int writes = 0;
  int stall_at = 100;
  int last_zero_tick_marker = -1;

 private:
  FiClock& clock_;
};

TEST(FaultInjection, StallInsideATickFaultsTheNextTick) {
  const auto cfg = fi_config("[]");
  FiClock clock;
  FiSlowWriteClockHal hal(clock);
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

// ---- Validation --------------------------------------------------------------------------

std::string fi_single_error(const std::string& text) {
  const ConfigResult r = parse_config(text, "f.yaml");
  EXPECT_FALSE(r.config) << "accepted:\n" << text;
  EXPECT_EQ(r.errors.size(), 1u) << joined(r.errors);
  return r.errors.empty() ? std::string() : r.errors.front();
}

TEST(FaultInjectionConfig, EntriesAreReadWithTheirDefaults) {
  const ConfigResult r = parse_config(
      "plant:\n"
      "  faults:\n"
      "    - {kind: encoder_glitch, at_s: 2.0, joint: 2, counts: -500}\n"
      "    - {kind: encoder_freeze, at_s: 1, joint: 1}\n"
      "    - {kind: dac_write_fail, at_s: 0}\n"
      "    - {kind: corrupt_parameter, at_s: 3.5}\n",
      "f.yaml");
  ASSERT_TRUE(r.config) << joined(r.errors);
  const auto& f = r.config->plant.faults;
  ASSERT_EQ(f.size(), 4u);
  EXPECT_EQ(f[0].kind, InjectedFaultKind::kEncoderGlitch);
  EXPECT_EQ(f[0].joint, 1);
  EXPECT_EQ(f[0].counts, -500);
  EXPECT_DOUBLE_EQ(f[0].at_s, 2.0);
  EXPECT_EQ(f[1].kind, InjectedFaultKind::kEncoderFreeze);
  EXPECT_EQ(f[1].joint, 0);
  EXPECT_EQ(f[2].kind, InjectedFaultKind::kDacWriteFail);
  EXPECT_EQ(f[3].kind, InjectedFaultKind::kCorruptParameter);
  EXPECT_EQ(f[3].joint, 0) << "corrupt_parameter's joint defaults to 1";
  // The defaults of the new limits.
  const ConfigResult d = parse_config("{}\n", "f.yaml");
  ASSERT_TRUE(d.config);
  EXPECT_TRUE(d.config->plant.faults.empty());
  EXPECT_DOUBLE_EQ(d.config->loop.stall_limit_ms, 20.0);
  EXPECT_GT(d.config->limits.encoder_frozen_s, 0.0);
  // The SimHal takes every kind, corrupt_parameter too (the core applies it to the controllers
  // when the HAL says so); at_s becomes whole periods.
  SimPlantParams p;
  add_sim_faults(r.config->plant, r.config->loop.period_s, p);
  ASSERT_EQ(p.fault_count, 4u);
  EXPECT_EQ(p.faults[0].at_periods, 2000u);
  EXPECT_EQ(p.faults[0].joint, 1);
  EXPECT_EQ(p.faults[2].kind, SimFaultKind::kDacWriteFail);
  EXPECT_EQ(p.faults[3].kind, SimFaultKind::kCorruptGain);
  EXPECT_EQ(p.faults[3].at_periods, 3500u);
}

TEST(FaultInjectionConfig, BadEntriesNameTheirPosition) {
  EXPECT_EQ(fi_single_error("plant:\n  faults:\n    - {kind: meteor, at_s: 1}\n"),
            "f.yaml:3:14: plant.faults[0].kind: expected one of encoder_glitch | encoder_freeze | "
            "dac_write_fail | corrupt_parameter, got meteor");
  EXPECT_EQ(fi_single_error("plant:\n  faults:\n    - {kind: encoder_freeze, joint: 1}\n"),
            "f.yaml:3:7: plant.faults[0].at_s: missing (required for encoder_freeze)");
  EXPECT_EQ(fi_single_error("plant:\n  faults:\n    - {kind: encoder_freeze, at_s: 1, joint: 3}\n"),
            "f.yaml:3:46: plant.faults[0].joint: expected a joint, 1 or 2, got 3");
  EXPECT_EQ(fi_single_error("plant:\n  faults:\n    - {kind: encoder_glitch, at_s: 1, joint: 1, "
                            "counts: 0}\n"),
            "f.yaml:3:57: plant.faults[0].counts: expected a non-zero jump in counts, "
            "|counts| <= 16777216, got 0");
  EXPECT_EQ(fi_single_error(
                "plant:\n  faults:\n    - {kind: encoder_freeze, at_s: 1, joint: 1, counts: 5}\n"),
            "f.yaml:3:49: plant.faults[0].counts: unknown key (known keys: at_s, joint, kind)");
  EXPECT_EQ(fi_single_error("plant:\n  faults:\n    - {kind: dac_write_fail, at_s: -1}\n"),
            "f.yaml:3:36: plant.faults[0].at_s: expected a time in [0, 1e6] s after entering "
            "Running, got -1");
  EXPECT_EQ(fi_single_error("plant:\n  faults: {kind: dac_write_fail}\n"),
            "f.yaml:2:11: plant.faults: expected a list of faults like {kind: encoder_glitch, "
            "at_s: 2.0, ...}, got {kind: dac_write_fail}");
  EXPECT_EQ(fi_single_error("plant:\n  faults:\n    - dac_write_fail\n"),
            "f.yaml:3:7: plant.faults[0]: expected a mapping {kind: ..., at_s: ...}, got "
            "dac_write_fail");
  EXPECT_EQ(fi_single_error("plant:\n  counts_per_rev: 0\n  faults:\n"
                            "    - {kind: encoder_glitch, at_s: 1, joint: 1, counts: 9}\n"),
            "f.yaml:4:57: plant.faults[0].counts: an encoder glitch needs a quantised encoder, but "
            "plant.counts_per_rev is 0");
  std::string nine = "plant:\n  faults:\n";
  for (int i = 0; i < 9; ++i) nine += "    - {kind: dac_write_fail, at_s: 1}\n";
  EXPECT_EQ(fi_single_error(nine), "f.yaml:3:5: plant.faults: expected at most 8 faults, got 9");
}

TEST(FaultInjectionConfig, NeverOnTheRig) {
  std::string rig;
  {
    std::ifstream in(test::source_path("config/rig.yaml"), std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    rig = ss.str();
  }
  const auto at = rig.find("  noise_seed: 1\n");
  ASSERT_NE(at, std::string::npos);
  rig.insert(at + 16, "  faults: [{kind: dac_write_fail, at_s: 1}]\n");
  const ConfigResult r = parse_config(rig, "rig.yaml");
  ASSERT_FALSE(r.config);
  ASSERT_EQ(r.errors.size(), 1u) << joined(r.errors);
  EXPECT_NE(r.errors[0].find("plant.faults: fault injection is for the sim backend only, but "
                             "hal.backend is comedi"),
            std::string::npos)
      << r.errors[0];
  EXPECT_EQ(r.errors[0].rfind("rig.yaml:", 0), 0u) << r.errors[0];
}

TEST(FaultInjectionConfig, NewLimitsAreRangeChecked) {
  EXPECT_EQ(fi_single_error("loop:\n  stall_limit_ms: 0.5\n"),
            "f.yaml:2:19: loop.stall_limit_ms: expected a duration in [1, 10000] ms, got 0.5");
  EXPECT_EQ(fi_single_error("limits:\n  encoder_frozen_s: 0\n"),
            "f.yaml:2:21: limits.encoder_frozen_s: expected a duration in (0, 60] s, got 0");
  EXPECT_EQ(fi_single_error("limits:\n  encoder_frozen_u_V: 11\n"),
            "f.yaml:2:23: limits.encoder_frozen_u_V: expected a voltage in (0, 10] V, got 11");
  const ConfigResult ok =
      parse_config("loop:\n  stall_limit_ms: 1000\nlimits:\n  encoder_frozen_s: 0.5\n", "f.yaml");
  ASSERT_TRUE(ok.config) << joined(ok.errors);
  EXPECT_DOUBLE_EQ(ok.config->loop.stall_limit_ms, 1000.0);
  EXPECT_DOUBLE_EQ(ok.config->limits.encoder_frozen_s, 0.5);
}

}  // namespace
}  // namespace armctl
