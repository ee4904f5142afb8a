// Holding on the simulated rig at 2000 counts/rev, both controllers: the in-position window
// (run.hold_window_counts, run.hold_settle_s) keeps the hold quiet (no count limit cycle, u at
// rest) and a push brings back full control at once. Judged on the plant's true state, through
// a HAL that is the sim backend plus an external torque on the arm (a hand's push, in the
// model's volt units: it adds to u in (43)).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <optional>

#include "config/config.h"
#include "hal/sim/sim_config.h"
#include "hal/sim/sim_plant.h"
#include "runtime/control_core.h"
#include "support/fake_hal.h"
#include "support/test_support.h"

namespace armctl {
namespace {

struct HoldBench {
  explicit HoldBench(const char* controller)
      : cfg(make_config(controller)), sim(params()), hal(sim) {
    core.emplace(cfg, hal);
    core->prime();
  }
  static Config make_config(const char* controller) {
    Config c = *test::shipped_sim_config();
    c.run.approach = ApproachMode::kSmooth;
    c.run.autostart = false;
    EXPECT_TRUE(parse_controller_kind(controller, c.controller.type)) << controller;
    return c;
  }
  SimPlantParams params() const { return sim_plant_params(cfg.plant, cfg.loop.period_s); }
  Vec2 tip() { return Kinematics(cfg.model).forward(sim.plant().q()); }
  void tick() {
    core->tick(k++, rec);
    ASSERT_EQ(rec.fault, FaultCode::kNone) << "tick " << rec.tick;
  }
  // Start, 3 s of the circle, stop; returns once Holding begins.
  void run_then_stop() {
    tick();
    core->command(Command::kStart);
    while (!(rec.state == LoopState::kRunning && rec.t_s >= 3.0) && k < 60000) tick();
    ASSERT_EQ(rec.state, LoopState::kRunning);
    core->command(Command::kStop);
    while (rec.state != LoopState::kHolding && k < 70000) tick();
    ASSERT_EQ(rec.state, LoopState::kHolding);
  }
  Config cfg;
  SimHal sim;
  test::FakeHal hal;  // the sim backend plus hal.push_V, an external torque on the arm
  std::optional<ControlCore> core;
  std::uint64_t k = 0;
  TickRecord rec;
};

struct HoldFigures {
  double u_rms_V = 0.0;      // the larger joint's RMS of u [V]
  double flips_per_s = 0.0;  // the busier encoder's count changes per second
  double tip_max_m = 0.0;    // largest true tip distance from the hold point [m]
};

// n ticks of Holding, measured.
HoldFigures measure_hold(HoldBench& b, int n) {
  HoldFigures f;
  Vec2 sum_u2 = Vec2::Zero();
  std::array<int, 2> flips{};
  HalReading prev;
  b.sim.plant().measure(prev);
  for (int i = 0; i < n; ++i) {
    b.tick();
    if (b.rec.state != LoopState::kHolding) {
      ADD_FAILURE() << "left Holding at tick " << b.rec.tick;
      break;
    }
    sum_u2 += Vec2(b.rec.u[0] * b.rec.u[0], b.rec.u[1] * b.rec.u[1]);
    HalReading now;
    b.sim.plant().measure(now);
    for (std::size_t j = 0; j < 2; ++j) flips[j] += now.counts[j] != prev.counts[j] ? 1 : 0;
    prev = now;
    const Vec2 hold_point(b.rec.yd[0], b.rec.yd[1]);
    f.tip_max_m = std::max(f.tip_max_m, (b.tip() - hold_point).norm());
  }
  const double s = n * b.cfg.loop.period_s;
  f.u_rms_V = std::sqrt((sum_u2 / n).maxCoeff());
  f.flips_per_s = std::max(flips[0], flips[1]) / s;
  return f;
}

class HoldBothControllers : public ::testing::TestWithParam<const char*> {};

// Inverse dynamics on its stiffness M Kp' alone comes to rest more than the window off the point
// (stopped against Coulomb friction) and then limit-cycles there under full control (1.37 V rms,
// 193 flips/s in this scenario); Holding's (55) therefore compensates the friction at the
// approach velocity and low-passes (56) (control/inverse_dynamics.h).
INSTANTIATE_TEST_SUITE_P(Controllers, HoldBothControllers,
                         ::testing::Values("synthetic-velocity", "inverse-dynamics"));

// The inverse-dynamics hold faults 'encoder frozen' 0.33 s in if a still joint's command
// carries the other joint's spikes: 3 s of Holding must pass without a fault.
TEST(HoldInverseDynamics, LastsWithoutAFrozenEncoderFault) {
  HoldBench b("inverse-dynamics");
  ASSERT_NO_FATAL_FAILURE(b.run_then_stop());
  for (int i = 0; i < 3000; ++i) {
    ASSERT_NO_FATAL_FAILURE(b.tick());
    ASSERT_EQ(b.rec.state, LoopState::kHolding);
  }
}

// Holding from its first tick: the arrival's 0.5 s with u RMS <= 0.05 V (the inverse-dynamics
// stop ends with the tip some 2.4 mm behind the point, its tracking lag, so the arm still moves
// a few counts: neither its counts nor its distance are judged there), then 3 s quiet (u RMS <=
// 0.05 V, <= 10 count changes a second on either encoder) with the true tip within 0.5 mm of the
// hold point.
TEST_P(HoldBothControllers, TheHoldIsQuietAndStaysOnThePoint) {
  HoldBench b(GetParam());
  ASSERT_NO_FATAL_FAILURE(b.run_then_stop());
  const HoldFigures arrival = measure_hold(b, 500);
  const HoldFigures f = measure_hold(b, 3000);
  std::printf(
      "[ hold     ] %s: arrival (0.5 s) u rms %.4f V, %.1f flips/s, true tip within %.3f mm; "
      "then 3 s: u rms %.4f V, %.1f flips/s, true tip within %.3f mm\n",
      GetParam(), arrival.u_rms_V, arrival.flips_per_s, arrival.tip_max_m * 1e3, f.u_rms_V,
      f.flips_per_s, f.tip_max_m * 1e3);
  EXPECT_LE(arrival.u_rms_V, 0.05);
  EXPECT_LE(f.u_rms_V, 0.05);
  EXPECT_LE(f.flips_per_s, 10.0);
  EXPECT_LE(f.tip_max_m, 0.5e-3);
}

// A hand's push of 1 V for 50 ms on one joint, after 1 s of rest: full control answers it at
// once (the command opposes the push within it) and brings the true tip back within 1 mm of
// the hold point in 0.5 s; then the hold is quiet again.
TEST_P(HoldBothControllers, APushBringsBackFullControlAndTheArmBack) {
  HoldBench b(GetParam());
  ASSERT_NO_FATAL_FAILURE(b.run_then_stop());
  for (int joint = 0; joint < 2; ++joint) {
    for (int i = 0; i < 1000; ++i) ASSERT_NO_FATAL_FAILURE(b.tick());
    const Vec2 hold_point(b.rec.yd[0], b.rec.yd[1]);
    EXPECT_EQ(b.rec.u[0], 0.0) << "not at rest before the push on joint " << joint + 1;
    EXPECT_EQ(b.rec.u[1], 0.0) << "not at rest before the push on joint " << joint + 1;
    b.hal.push_V(joint) = 1.0;
    double opposing = 0.0, pushed_away = 0.0;
    for (int i = 0; i < 50; ++i) {
      ASSERT_NO_FATAL_FAILURE(b.tick());
      opposing = std::max(opposing, -b.rec.u[joint]);
      pushed_away = std::max(pushed_away, (b.tip() - hold_point).norm());
    }
    b.hal.push_V.setZero();
    for (int i = 0; i < 500; ++i) ASSERT_NO_FATAL_FAILURE(b.tick());
    const double back = (b.tip() - hold_point).norm();
    const HoldFigures after = measure_hold(b, 1000);  // from 0.5 s after the push's end
    std::printf(
        "[ hold     ] %s, push on joint %d: tip pushed %.2f mm away, the command opposed it "
        "with %.3f V; %.3f mm from the hold point 0.5 s later; then u rms %.4f V, %.1f "
        "flips/s\n",
        GetParam(), joint + 1, pushed_away * 1e3, opposing, back * 1e3, after.u_rms_V,
        after.flips_per_s);
    EXPECT_GT(pushed_away, 1e-3) << "the push must move the arm for the test to mean anything";
    EXPECT_GE(opposing, 0.2) << "full control did not answer the push within its 50 ms";
    EXPECT_LE(back, 1e-3) << "the tip is not back within 1 mm 0.5 s after the push";
    EXPECT_LE(after.tip_max_m, 1e-3);
    EXPECT_LE(after.flips_per_s, 10.0);
  }
}

}  // namespace
}  // namespace armctl
