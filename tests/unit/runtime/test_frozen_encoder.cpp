// The frozen-encoder rule (runtime/frozen_encoder.h), on its own and in the loop: a joint that
// rightly stays on one count as a stop ends, under late wake-ups, is no frozen encoder; a
// reading that freezes as the stop begins is still caught, and so is one that stays put when a
// run starts from a still hold.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>

#include "config/config.h"
#include "hal/sim/sim_config.h"
#include "hal/sim/sim_plant.h"
#include "runtime/control_core.h"
#include "runtime/frozen_encoder.h"
#include "runtime/periodic_loop.h"
#include "runtime/spsc_ring.h"
#include "support/fake_hal.h"
#include "support/test_support.h"

namespace armctl {
namespace {

// The rule on a joint whose reading stays on one count: while the reference settles (Stopping,
// Holding), spikes such as the other joint's count flips put on its command (1.5 V every 12 ms,
// 0 between) are no frozen encoder however long, a sustained 0.6 V is one after
// limits.encoder_frozen_s; while the reference moves at speed, the present |u| counts.
TEST(FrozenEncoderWatch, WhileTheReferenceSettlesOnlyASustainedCommandIsAFrozenEncoder) {
  const LimitsConfig limits;  // 0.15 s, 0.5 V
  const auto run = [&limits](bool settling, auto u_at) {
    FrozenEncoderWatch w;
    FrozenEncoderWatch::Reading r;
    r.q = r.prev_q = Vec2(0.3, 1.2);
    r.have_prev = true;
    r.settling = settling;
    for (std::uint64_t k = 1; k <= 2000; ++k) {
      r.prev_k = k - 1;
      r.k = k;
      r.held_u = Vec2(0.0, u_at(k));
      if (w.frozen(r, limits, 1e-3)) return k;
    }
    return std::uint64_t{0};
  };
  const auto spikes = [](std::uint64_t k) { return k % 12 == 0 ? 1.5 : 0.0; };
  const auto sustained = [](std::uint64_t) { return 0.6; };
  EXPECT_EQ(run(true, spikes), 0u) << "a held arm's spikes taken for a frozen encoder";
  // Spikes of both signs, 1.5 V every other tick: mean |u| 0.75 V, mean u 0.
  const auto both_ways = [](std::uint64_t k) {
    return k % 2 == 0 ? (k % 4 == 0 ? 1.5 : -1.5) : 0.0;
  };
  EXPECT_EQ(run(true, both_ways), 0u) << "a limit cycle's spikes taken for a frozen encoder";
  EXPECT_EQ(run(true, sustained), 151u);
  EXPECT_EQ(run(false, sustained), 151u);
  EXPECT_EQ(run(false, spikes), 156u) << "moving: the first spike past encoder_frozen_s";
}

Config stop_config(const char* controller) {
  Config c = *test::shipped_sim_config();
  c.run.approach = ApproachMode::kSmooth;
  c.run.autostart = false;
  EXPECT_TRUE(parse_controller_kind(controller, c.controller.type)) << controller;
  return c;
}

// A loaded machine's wake-ups: every `every`-th one late_ns late, the rest 20 us late.
class EveryNthWakeLate final : public LoopClock {
 public:
  EveryNthWakeLate(std::uint64_t every, std::int64_t late_ns) : every_(every), late_ns_(late_ns) {}
  std::int64_t now_ns() noexcept override { return now_; }
  void sleep_until_ns(std::int64_t deadline_ns) noexcept override {
    if (deadline_ns > now_) now_ = deadline_ns;
    now_ += (++wakes_ % every_ == 0 ? late_ns_ : 0) + 20'000;
  }

 private:
  std::int64_t now_ = 1'000'000'000;
  std::uint64_t wakes_ = 0;
  std::uint64_t every_;
  std::int64_t late_ns_;
};

// Through PeriodicLoop on that clock, from a smooth approach: 3 s of the circle, the stop, then
// 4 s of Holding; returns the fault the core ended with.
FaultCode stop_under_late_wakeups(const char* controller, std::uint64_t every,
                                  std::int64_t late_ns) {
  const Config c = stop_config(controller);
  SimHal sim(sim_plant_params(c.plant, c.loop.period_s));
  ControlCore core(c, sim, &sim);
  core.prime();
  EveryNthWakeLate clock(every, late_ns);
  SpscRing<TickRecord> telemetry(1024);
  SpscRing<LoopEvent> events(256);
  PeriodicLoop loop(core, clock, 1'000'000, 100, telemetry, events, kDefaultStallLimitNs);
  TickRecord r;
  const auto run = [&](std::uint64_t ticks) {
    loop.run_ticks(ticks);
    while (telemetry.pop(r)) {
    }
  };
  run(10);
  core.command(Command::kStart);
  for (int i = 0; i < 200 && core.fault() == FaultCode::kNone; ++i) {
    run(100);
    if (r.state == LoopState::kRunning && r.t_s >= 3.0) break;
  }
  EXPECT_EQ(r.state, LoopState::kRunning) << controller;
  core.command(Command::kStop);
  for (int i = 0; i < 45 && core.fault() == FaultCode::kNone; ++i) run(100);
  EXPECT_EQ(core.state(),
            core.fault() == FaultCode::kNone ? LoopState::kHolding : LoopState::kFault);
  return core.fault();
}

// The inverse-dynamics stop under these wake-ups leaves joint 2 on one count for 150 ms as it
// comes to rest, while joint 1's count flips put 1.5 V spikes on its command (Euler velocity
// (56)): judged by the present |u|, that was a frozen encoder (the sanitizer gate's hold test
// met it on a loaded machine).
TEST(FrozenEncoderWatch, AJointComingToRestUnderLateWakeUpsIsNoFrozenEncoder) {
  struct Pattern {
    std::uint64_t every;
    std::int64_t late_ns;
  };
  for (const char* controller : {"inverse-dynamics", "synthetic-velocity"}) {
    for (const Pattern p : {Pattern{29, 3'100'000}, Pattern{37, 5'100'000}, Pattern{13, 2'100'000},
                            Pattern{50, 12'100'000}}) {
      EXPECT_EQ(stop_under_late_wakeups(controller, p.every, p.late_ns), FaultCode::kNone)
          << controller << ": every " << p.every << "th wake-up " << p.late_ns << " ns late";
    }
  }
}

// The core on the sim backend behind a FakeHal, whose readings a test can hold still.
struct HeldReadingsBench {
  explicit HeldReadingsBench(const Config& config)
      : c(config), sim(sim_plant_params(c.plant, c.loop.period_s)), hal(sim), core(c, hal) {
    core.prime();
    core.tick(k++, rec);
    core.command(Command::kStart);
  }
  void tick() { core.tick(k++, rec); }
  Config c;
  SimHal sim;
  test::FakeHal hal;
  ControlCore core;
  std::uint64_t k = 0;
  TickRecord rec;
};

// Readings that freeze as the stop begins, while the reference still moves at speed: the
// controller drives one way, and the mean rule catches it within the stop.
TEST(FrozenEncoderWatch, AReadingFrozenAtTheStopIsCaught) {
  for (const char* controller : {"synthetic-velocity", "inverse-dynamics"}) {
    HeldReadingsBench b(stop_config(controller));
    while (!(b.rec.state == LoopState::kRunning && b.rec.t_s >= 3.0) && b.k < 20000) b.tick();
    ASSERT_EQ(b.rec.state, LoopState::kRunning) << controller;
    b.core.command(Command::kStop);
    b.hal.hold_readings = true;
    const std::uint64_t frozen_k = b.k;
    while (b.rec.fault == FaultCode::kNone && b.k < frozen_k + 2000) b.tick();
    const double detected_s = static_cast<double>(b.k - frozen_k) * b.c.loop.period_s;
    std::printf("[ frozen   ] %s: readings frozen at the stop, fault '%s' %.3f s later\n",
                controller, to_string(b.rec.fault), detected_s);
    EXPECT_EQ(b.rec.fault, FaultCode::kEncoderFrozen) << controller;
    EXPECT_LE(detected_s, b.c.run.stop_time_s) << controller << ": not caught within the stop";
  }
}

// A start from a long hold (the counts unchanged for longer than limits.encoder_frozen_s at a
// low voltage) drives above limits.encoder_frozen_u_V before the first count can change: the
// stillness clock starts again with the run, so that this is no frozen encoder at once (the
// TSan gate's scope test found a start from Holding faulted 2 ticks later). A count that then
// stays put is still caught, encoder_frozen_s after the start.
TEST(FrozenEncoderWatch, AStartFromAStillHoldIsNoFrozenEncoderAtOnce) {
  Config c = stop_config("synthetic-velocity");
  c.run.approach = ApproachMode::kNone;
  HeldReadingsBench b(c);
  for (int i = 0; i < 3000; ++i) b.tick();
  b.core.command(Command::kStop);
  for (int i = 0; i < 600; ++i) b.tick();
  ASSERT_EQ(b.rec.state, LoopState::kHolding);
  b.hal.hold_readings = true;  // 0.5 s resting on one count at a holding voltage
  for (int i = 0; i < 500; ++i) {
    b.tick();
    ASSERT_EQ(b.rec.fault, FaultCode::kNone) << "a hold at low voltage is no frozen encoder";
  }
  b.core.command(Command::kStart);
  const std::uint64_t start_k = b.k;
  std::uint64_t fault_k = 0;
  for (int i = 0; i < 2000 && fault_k == 0; ++i) {
    b.tick();
    if (b.rec.fault != FaultCode::kNone) fault_k = b.rec.tick;
  }
  ASSERT_NE(fault_k, 0u) << "readings that never move under a driven start: a frozen encoder";
  EXPECT_EQ(b.rec.fault, FaultCode::kEncoderFrozen);
  EXPECT_GE(static_cast<double>(fault_k - start_k) * c.loop.period_s, c.limits.encoder_frozen_s)
      << "faulted " << fault_k - start_k << " ticks after the start";
}

}  // namespace
}  // namespace armctl
