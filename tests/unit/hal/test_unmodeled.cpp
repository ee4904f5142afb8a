// plant.unmodeled (hal/sim/unmodeled.h): the simulated rig's effects the model lacks, each on
// SimPlant directly (stick/slip, cogging, the amplifier's lag, the D/A's step, the output's
// delay), the plain model's trajectory unchanged with all of them off, and their configuration
// keys (checked with file:line:column, restart-only).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "config/config.h"
#include "config/schema.h"
#include "hal/sim/sim_config.h"
#include "hal/sim/sim_plant.h"
#include "runtime/control_core.h"
#include "support/test_support.h"

namespace armctl {
namespace {

constexpr double kStribeck_rad_s = 0.05;

SimPlantParams friction_plant(double a1, double a2) {
  SimPlantParams p;
  p.counts_per_rev = 0;
  p.unmodeled.static_friction_V = {a1, a2};
  p.unmodeled.stribeck_velocity_rad_s = {kStribeck_rad_s, kStribeck_rad_s};
  return p;
}

// The breakaway level of joint j pushed in the positive direction: theta_9 or theta_11 plus a_j.
double breakaway_up(const SimPlantParams& p, int j) {
  return p.theta[8 + 2 * static_cast<std::size_t>(j)] + p.unmodeled.static_friction_V(j);
}

TEST(UnmodeledFriction, AtRestBelowBreakawayItSticksExactly) {
  const SimPlantParams p = friction_plant(0.4, 0.3);
  SimPlant plant(p);
  const Vec2 u(breakaway_up(p, 0) - 0.02, -(p.theta[11] + 0.3) + 0.02);  // both just below
  for (int k = 0; k < 2000; ++k) {
    plant.step(u);
    ASSERT_EQ(plant.qdot(), Vec2::Zero()) << "period " << k << ": no creep, no chattering";
    ASSERT_EQ(plant.q(), p.q0_rad) << "period " << k;
  }
  EXPECT_TRUE(plant.unmodeled().stuck(0));
  EXPECT_TRUE(plant.unmodeled().stuck(1));
  // The model alone (tanh Coulomb (47)) cannot hold the arm under that command.
  SimPlantParams plain = p;
  plain.unmodeled = UnmodeledParams{};
  SimPlant model(plain);
  for (int k = 0; k < 100; ++k) model.step(u);
  EXPECT_GT(std::abs(model.q()(0) - p.q0_rad(0)), 1e-3);
}

TEST(UnmodeledFriction, AboveBreakawayItMovesAndSlowsToRestAgain) {
  const SimPlantParams p = friction_plant(0.4, 0.3);
  SimPlant plant(p);
  const Vec2 push(breakaway_up(p, 0) + 0.05, 0.0);
  for (int k = 0; k < 50; ++k) plant.step(push);
  EXPECT_GT(plant.qdot()(0), 0.01) << "released above the breakaway level";
  EXPECT_FALSE(plant.unmodeled().stuck(0));
  // Coasting at 0 V, friction stops it in finite time and holds it: exactly still, no
  // oscillation about zero speed.
  for (int k = 0; k < 3000; ++k) plant.step(Vec2::Zero());
  const Vec2 rest = plant.q();
  EXPECT_EQ(plant.qdot(), Vec2::Zero());
  for (int k = 0; k < 500; ++k) {
    plant.step(Vec2::Zero());
    ASSERT_EQ(plant.q(), rest);
  }
}

TEST(UnmodeledFriction, OneJointStuckTheOtherMoves) {
  const SimPlantParams p = friction_plant(0.4, 0.3);
  SimPlant plant(p);
  // Joint 2 driven above its breakaway; joint 1 at 0 V holds against the coupling of M-bar (44).
  const Vec2 u(0.0, breakaway_up(p, 1) + 0.1);
  for (int k = 0; k < 200; ++k) {
    plant.step(u);
    ASSERT_EQ(plant.qdot()(0), 0.0) << "period " << k;
    ASSERT_EQ(plant.q()(0), p.q0_rad(0)) << "period " << k;
  }
  EXPECT_TRUE(plant.unmodeled().stuck(0));
  EXPECT_FALSE(plant.unmodeled().stuck(1));
  EXPECT_GT(plant.q()(1) - p.q0_rad(1), 1e-3) << "joint 2 turned";
}

TEST(UnmodeledCogging, TheRippleRepeatsEvery2PiOverNInPosition) {
  SimPlantParams p;
  p.counts_per_rev = 0;
  p.unmodeled.cogging_V = {0.2, 0.0};
  p.unmodeled.cogging_cycles_per_rev = {24, 0};
  SimPlant plant(p);
  // At rest and 0 V the model's terms vanish: joint 1's acceleration over one sample is the
  // ripple's alone, c sin(n q1) against the drive. Its zero crossings over one revolution.
  constexpr int kSamples = 4800;
  std::vector<double> crossings;
  double previous = 0.0;
  for (int i = 0; i <= kSamples; ++i) {
    const double q1 = 2.0 * M_PI * (i + 0.25) / kSamples;
    plant.set_state({q1, p.q0_rad(1)}, Vec2::Zero());
    plant.step(Vec2::Zero());
    const double accel = plant.qdot()(0);
    if (i > 0 && (accel > 0.0) != (previous > 0.0)) crossings.push_back(q1);
    previous = accel;
  }
  ASSERT_EQ(crossings.size(), 48u) << "two zero crossings per cycle, n = 24 cycles";
  const double period = (crossings[46] - crossings[0]) / 23.0;  // [rad]
  EXPECT_NEAR(period, 2.0 * M_PI / 24.0, 2.0 * M_PI / kSamples);
}

TEST(UnmodeledAmplifier, TheLagReaches63PercentAtOneTimeConstant) {
  SimPlantParams p;
  p.counts_per_rev = 0;
  constexpr double kTimeConstant_s = 0.005;  // 5 periods of 1 ms
  p.unmodeled.amplifier_bandwidth_hz = {1.0 / (2.0 * M_PI * kTimeConstant_s), 0.0};
  SimPlant plant(p);
  SimPlant ideal(SimPlantParams{});
  for (int k = 0; k < 5; ++k) plant.step({1.0, 1.0});
  EXPECT_NEAR(plant.unmodeled().torque()(0), 1.0 - std::exp(-1.0), 1e-12);
  EXPECT_EQ(plant.unmodeled().torque()(1), 1.0) << "joint 2's amplifier is ideal";
  for (int k = 0; k < 5; ++k) ideal.step({1.0, 1.0});
  EXPECT_LT(plant.qdot()(0), ideal.qdot()(0)) << "the arm feels the lagging torque";
}

TEST(UnmodeledDac, CommandsAreQuantisedTo20VOver2PowBits) {
  SimPlantParams p;
  p.unmodeled.dac_bits = 8;
  SimPlant eight(p);
  const double step8 = 20.0 / 256.0;
  eight.step({0.05, -0.03});
  EXPECT_EQ(eight.applied_u(), Vec2(step8, 0.0)) << "to the nearest step";
  eight.step({3.0 * step8 + 0.4 * step8, -2.0 * step8 - 0.6 * step8});
  EXPECT_EQ(eight.applied_u(), Vec2(3.0 * step8, -3.0 * step8));
  p.unmodeled.dac_bits = 14;  // the s626
  SimPlant s626(p);
  s626.step({1.0, 12.0});
  const double step14 = 20.0 / 16384.0;
  EXPECT_EQ(s626.applied_u(), Vec2(819.0 * step14, 8191.0 * step14))
      << "saturated at +10 V, the top code is 2^13 - 1";
  s626.step({-10.0, 0.0});
  EXPECT_EQ(s626.applied_u()(0), -10.0);
}

TEST(UnmodeledDelay, AStepInUShowsExactlyNPeriodsLater) {
  constexpr int kDelay = 7;
  SimPlantParams p;
  p.unmodeled.output_delay_ticks = kDelay;
  SimPlant delayed(p);
  SimPlant prompt(SimPlantParams{});
  std::vector<Vec2> prompt_q;
  for (int k = 0; k < 60; ++k) {
    const Vec2 u = k < 10 ? Vec2::Zero() : Vec2(2.0, -1.0);
    delayed.step(u);
    prompt.step(u);
    prompt_q.push_back(prompt.q());
    if (k < 10 + kDelay) {
      ASSERT_EQ(delayed.q(), p.q0_rad) << "period " << k << ": the step has not arrived yet";
    } else {
      ASSERT_EQ(delayed.q(), prompt_q[static_cast<std::size_t>(k - kDelay)])
          << "period " << k << ": the same motion, " << kDelay << " periods late";
    }
  }
  EXPECT_NE(prompt_q[10], p.q0_rad);
}

// The plant's state as exact hexadecimal floats.
std::string hex_state(const SimPlant& plant) {
  char buf[200];
  std::snprintf(buf, sizeof buf, "%a %a %a %a", plant.q()(0), plant.q()(1), plant.qdot()(0),
                plant.qdot()(1));
  return buf;
}

// A closed-form command that sweeps both joints through fast and slow motion and reversals.
Vec2 sweep_u(int k) { return {3.0 * std::sin(k / 50.0), 2.0 * std::cos(k / 70.0) - 0.5}; }

TEST(UnmodeledOff, ThePlainModelsTrajectoryIsBitwiseUnchanged) {
  // Recorded from the plant without plant.unmodeled: the default plant (2000 counts, 10
  // substeps, Table 1), 3000 periods of sweep_u.
  SimPlantParams p;
  SimPlantParams zeros = p;
  zeros.unmodeled.cogging_V = {0.5, 0.5};  // no cycles: no ripple, nothing on
  ASSERT_FALSE(zeros.unmodeled.any());
  SimPlant plant(p), with_zeros(zeros);
  for (int k = 0; k < 3000; ++k) {
    plant.step(sweep_u(k));
    with_zeros.step(sweep_u(k));
    if (k == 1499)
      EXPECT_EQ(
          hex_state(plant),
          "0x1.78f91760b847fp+2 -0x1.cb1b42ddcba1p+4 0x1.933d7684a53e8p-2 -0x1.cf924296877f3p+4");
  }
  EXPECT_EQ(
      hex_state(plant),
      "0x1.370ca06a96bafp+3 -0x1.7a81634160c85p+6 0x1.39164fe5dc145p+3 -0x1.09e25e57db00ep+6");
  EXPECT_EQ(hex_state(with_zeros), hex_state(plant));
}

// --- configuration ------------------------------------------------------------------------------

std::string unmodeled_error(const std::string& body) {
  const ConfigResult r = parse_config("plant:\n  unmodeled:\n" + body, "sim.yaml");
  if (r.errors.size() != 1) return "expected one error, got " + std::to_string(r.errors.size());
  return r.errors[0];
}

bool begins(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

TEST(UnmodeledConfig, EachBadValueIsNamedWithLineAndColumn) {
  const struct {
    const char* body;
    const char* begins;
  } cases[] = {
      {"    static_friction_V: [0.1, -0.2]\n    stribeck_velocity_rad_s: [0.1, 0.1]\n",
       "sim.yaml:3:24: plant.unmodeled.static_friction_V: expected 2 numbers >= 0"},
      {"    static_friction_V: [0.1, 0]\n    stribeck_velocity_rad_s: [-1, 0]\n",
       "sim.yaml:4:30: plant.unmodeled.stribeck_velocity_rad_s: expected 2 numbers >= 0"},
      {"    static_friction_V: [0.1, 0.2]\n    stribeck_velocity_rad_s: [0.1, 0]\n",
       "sim.yaml:4:30: plant.unmodeled.stribeck_velocity_rad_s: joint 2: expected a velocity > 0"},
      {"    static_friction_V: [0.1, 0]\n",
       "sim.yaml:3:24: plant.unmodeled.stribeck_velocity_rad_s: joint 1: expected a velocity > 0"},
      {"    cogging_V: [0.1, -1]\n", "sim.yaml:3:16: plant.unmodeled.cogging_V: expected 2"},
      {"    cogging_cycles_per_rev: [24, 2.5]\n",
       "sim.yaml:3:29: plant.unmodeled.cogging_cycles_per_rev: expected 2 whole numbers 0..1000"},
      {"    amplifier_bandwidth_hz: [500, 20000]\n",
       "sim.yaml:3:29: plant.unmodeled.amplifier_bandwidth_hz: expected 2 frequencies in [0, "
       "10000] Hz"},
      {"    dac_bits: 4\n", "sim.yaml:3:15: plant.unmodeled.dac_bits: expected 0 (ideal) or a "},
      {"    dac_bits: 25\n", "sim.yaml:3:15: plant.unmodeled.dac_bits: expected 0 (ideal) or a "},
      {"    output_delay_ticks: 101\n",
       "sim.yaml:3:25: plant.unmodeled.output_delay_ticks: expected an integer 0..100"},
      {"    output_delay_ticks: -1\n",
       "sim.yaml:3:25: plant.unmodeled.output_delay_ticks: expected an integer 0..100"},
      {"    dac_bit: 14\n", "sim.yaml:3:5: plant.unmodeled.dac_bit: unknown key"},
  };
  for (const auto& c : cases) {
    const std::string e = unmodeled_error(c.body);
    EXPECT_TRUE(begins(e, c.begins)) << c.body << "gave: " << e;
  }
}

TEST(UnmodeledConfig, TheKeysReachThePlant) {
  const ConfigResult r = parse_config(
      "plant:\n  unmodeled:\n    static_friction_V: [0.2, 0.1]\n"
      "    stribeck_velocity_rad_s: [0.02, 0.03]\n    cogging_V: [0.05, 0.04]\n"
      "    cogging_cycles_per_rev: [24, 18]\n    amplifier_bandwidth_hz: [800, 600]\n"
      "    dac_bits: 14\n    output_delay_ticks: 2\n",
      "sim.yaml");
  ASSERT_TRUE(r.config) << (r.errors.empty() ? "" : r.errors[0]);
  const UnmodeledParams u = sim_plant_params(r.config->plant, 1e-3).unmodeled;
  EXPECT_EQ(u.static_friction_V, Vec2(0.2, 0.1));
  EXPECT_EQ(u.stribeck_velocity_rad_s, Vec2(0.02, 0.03));
  EXPECT_EQ(u.cogging_V, Vec2(0.05, 0.04));
  EXPECT_EQ(u.cogging_cycles_per_rev, (std::array<int, 2>{24, 18}));
  EXPECT_EQ(u.amplifier_bandwidth_hz, Vec2(800.0, 600.0));
  EXPECT_EQ(u.dac_bits, 14);
  EXPECT_EQ(u.output_delay_ticks, 2);
  EXPECT_TRUE(u.any());
  const ConfigResult absent = parse_config("loop: {}\n", "sim.yaml");
  ASSERT_TRUE(absent.config);
  EXPECT_FALSE(sim_plant_params(absent.config->plant, 1e-3).unmodeled.any());
}

TEST(UnmodeledConfig, AReloadThatChangesThemIsRefusedWhileRunning) {
  const Config running;
  Config next = running;
  next.plant.unmodeled.output_delay_ticks = 3;
  EXPECT_EQ(reload_refusal(running, next, ArmMotion::kMoving),
            "plant.unmodeled.output_delay_ticks differs and needs a restart; nothing was applied");
  Config friction = running;
  friction.plant.unmodeled.static_friction_V(1) = 0.2;
  EXPECT_EQ(reload_refusal(running, friction, ArmMotion::kStill),
            "plant.unmodeled.static_friction_V differs and needs a restart; nothing was applied");
}

// config/bench-realistic.yaml is config/sim.yaml with plant.unmodeled filled in, and both
// controllers run it on the loop (3 s of the circle, the stop, 2 s of Holding) without a fault:
// stick/slip at rest is no frozen encoder, the ripple no encoder jump.
TEST(UnmodeledPreset, IsTheBenchConfigWithTheEffectsOnAndRunsWithoutAFault) {
  const ConfigResult preset = load_config(test::source_path("config/bench-realistic.yaml"));
  ASSERT_TRUE(preset.config) << (preset.errors.empty() ? "" : preset.errors[0]);
  for (const FieldChange& c : config_changes(*test::shipped_sim_config(), *preset.config)) {
    EXPECT_EQ(c.key.rfind("plant.unmodeled.", 0), 0u) << c.key << " differs from config/sim.yaml";
  }
  const UnmodeledParams u = sim_plant_params(preset.config->plant, 1e-3).unmodeled;
  EXPECT_GT(u.static_friction_V.minCoeff(), 0.0);
  EXPECT_GT(u.cogging_V.minCoeff(), 0.0);
  EXPECT_GT(u.amplifier_bandwidth_hz.minCoeff(), 0.0);
  EXPECT_EQ(u.dac_bits, 14);
  for (const ControllerKind kind :
       {ControllerKind::kSyntheticVelocity, ControllerKind::kInverseDynamics}) {
    Config c = *preset.config;
    c.controller.type = kind;
    c.run.autostart = false;
    SimHal sim(sim_plant_params(c.plant, c.loop.period_s));
    ControlCore core(c, sim, &sim);
    core.prime();
    TickRecord rec;
    std::uint64_t k = 0;
    core.tick(k++, rec);
    core.command(Command::kStart);
    while (k < 3000) core.tick(k++, rec);
    ASSERT_EQ(rec.state, LoopState::kRunning) << to_string(kind) << ": " << to_string(rec.fault);
    core.command(Command::kStop);
    while (k < 6000) core.tick(k++, rec);
    EXPECT_EQ(rec.state, LoopState::kHolding) << to_string(kind) << ": " << to_string(rec.fault);
  }
}

}  // namespace
}  // namespace armctl
