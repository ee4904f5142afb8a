// Fault injection through the sim backend's plant.faults, offline: ControlCore on SimHal for
// encoder glitch, frozen encoder, D/A write failure and a corrupted parameter, and the loads on
// the arm (a push, a payload, an amplifier loss) where they carry it into a limit. Each must end in
// Fault with 0 V written in the very tick that detects it, the right code, the state latched,
// and the tick's record (what the telemetry writes) showing Fault and u = 0; none may allocate.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "hal/sim/sim_plant.h"
#include "model/dynamics.h"
#include "model/kinematics.h"
#include "runtime/control_core.h"
#include "runtime/offline_sim.h"
#include "support/alloc_counter.h"
#include "support/fake_hal.h"
#include "support/sim_faults.h"

namespace armctl {
namespace {

using test::fi_config;

// Joint-1 limits [deg] around the shipped circle, whose q1 stays within 50.4..103.3 deg after the
// first second on the sim backend with either controller (armctl simulate --telemetry), and its
// start at q(0) = 45 deg.
constexpr double kTightQ1MinDeg = 40.0;
constexpr double kTightQ1MaxDeg = 108.0;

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
  test::FakeHal hal(sim);  // what reached the D/A, and in which tick
  ControlCore core(cfg, hal, &sim);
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
      run.written_at_fault = hal.last_u;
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

// A push the controller cannot hold (12 V on joint 2 against its 10 V D/A) folds the arm until
// the tip comes too near the base: the safety layer ends it at 0 V in the tick that sees it,
// although the push goes on.
TEST_P(FiBothControllers, ABigPushTripsALimitAt0V) {
  const auto cfg = fi_config(
      "[{kind: external_torque, at_s: 2.0, joint: 2, torque_V: 12, duration_s: 0.5}]", GetParam());
  const FiRun run = fi_run(*cfg, 3000);
  fi_expect_safe_fault(run, FaultCode::kWorkspace);
  EXPECT_GT(run.fault_tick, 2000u);
  EXPECT_LT(run.fault_tick, 2500u) << "within the push";
}

// Joint 1's amplifier lost (gain 0) under tight joint-1 limits the circle keeps clear of: the arm
// drifts off, and the limit ends it at 0 V in its tick.
TEST_P(FiBothControllers, ALostPhaseUnderATightLimitEndsAt0V) {
  for (const std::string faults :
       {"[]", "[{kind: amplifier_loss, at_s: 2.0, joint: 1, gain: 0}]"}) {
    Config cfg = *fi_config(faults, GetParam());
    cfg.limits.q_min_deg(0) = kTightQ1MinDeg;
    cfg.limits.q_max_deg(0) = kTightQ1MaxDeg;
    const FiRun run = fi_run(cfg, 4000);
    if (faults == "[]") {
      EXPECT_FALSE(run.faulted) << "the limits alone fault: " << to_string(run.latched);
      continue;
    }
    fi_expect_safe_fault(run, FaultCode::kJointLimit);
    EXPECT_GT(run.fault_tick, 2000u);
    EXPECT_LT(run.fault_tick, 2500u);
  }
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
  ControlCore core(*cfg, hal, &hal);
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

// The core corrupts a gain only when the FaultInjector it was given says so: a core given none
// (as on the rig's backends) runs the same configured corrupt_parameter clean.
TEST(FaultInjection, ACoreGivenNoInjectorNeverCorruptsAGain) {
  const auto cfg = fi_config("[{kind: corrupt_parameter, at_s: 0.5}]");
  SimHal hal(sim_plant_params(cfg->plant, cfg->loop.period_s));
  ControlCore core(*cfg, hal);
  core.prime();
  core.command(Command::kStart);
  TickRecord rec;
  for (std::uint64_t k = 0; k < 1000; ++k) {
    core.tick(k, rec);
    ASSERT_EQ(rec.state, LoopState::kRunning) << "tick " << k << ": " << to_string(rec.fault);
  }
  EXPECT_EQ(core.fault(), FaultCode::kNone);
}

TEST(FaultInjection, ExactPositionsFreezeIsDetectedToo) {
  const auto cfg =
      fi_config("[{kind: encoder_freeze, at_s: 1.0, joint: 2}]", "synthetic-velocity", 0);
  const FiRun run = fi_run(*cfg, 3000);
  fi_expect_safe_fault(run, FaultCode::kEncoderFrozen);
}

// The loads on the arm, on the loop: what a push does to the tip, and the tracking error after a
// payload or an amplifier loss, against the same run without them.

// The tip's displacement [m] after a push tau [V] of duration_s on the arm at q, by the model
// (43) linearised about q: M-bar dq'' = tau - Kv dq' - Kq dq. Kv = Kq = 0 is no reaction (the
// most the push can do); the synthetic-velocity law (57) with no filter lag and no quantisation
// reacts at most with Kv = Kp' + M-bar Ko (the feedback on xi-dot and omega_d's inertial term)
// and Kq = Kp' Ko + Ki' (the position loop (17) through Kp' and the integral).
double pushed_tip_m(const Kinematics& kin, const Dynamics& dyn, const Eigen::Vector2d& q,
                    const Eigen::Vector2d& tau, double duration_s, const Mat2& kv, const Mat2& kq) {
  const Mat2 m_inv = dyn.inertia(q).inverse();
  Eigen::Vector2d dq = Eigen::Vector2d::Zero(), dv = Eigen::Vector2d::Zero();
  constexpr int kSteps = 10000;
  const double h = duration_s / kSteps;
  for (int i = 0; i < kSteps; ++i) {  // semi-implicit Euler, h = 1 us
    dv += h * m_inv * (tau - kv * dv - kq * dq);
    dq += h * dv;
  }
  return (kin.forward(q + dq) - kin.forward(q)).norm();
}

double tip_distance(const Kinematics& kin, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (kin.forward(a) - kin.forward(b)).norm();
}

TEST(InjectedLoadsOnTheLoop, APushMovesTheTipByWhatTheModelBoundsAndTheArmComesBack) {
  const auto cfg =
      fi_config("[{kind: external_torque, at_s: 2.0, joint: 2, torque_V: 8, duration_s: 0.01}]");
  const auto none = fi_config("[]");
  const FiRun a = fi_run(*cfg, 3500);
  const FiRun b = fi_run(*none, 3500);
  EXPECT_EQ(a.allocations, 0u);
  for (std::uint64_t k = 0; k <= 2000; ++k)
    ASSERT_EQ(a.readings[k].exact_q, b.readings[k].exact_q) << k;
  EXPECT_NE(a.readings[2001].exact_q, b.readings[2001].exact_q);
  const Kinematics kin(cfg->model);
  const Dynamics dyn(cfg->plant.theta);
  const auto& g = cfg->controller.synthetic_velocity;
  const Mat2 m = dyn.inertia(a.readings[2000].exact_q);
  const Mat2 kv = Mat2(g.kp.asDiagonal()) + m * g.ko.asDiagonal();
  const Mat2 kq = Mat2((g.kp.cwiseProduct(g.ko) + g.ki).asDiagonal());
  const Eigen::Vector2d tau(0.0, 8.0);
  const double upper =
      pushed_tip_m(kin, dyn, a.readings[2000].exact_q, tau, 0.01, Mat2::Zero(), Mat2::Zero());
  const double lower = pushed_tip_m(kin, dyn, a.readings[2000].exact_q, tau, 0.01, kv, kq);
  const double measured = tip_distance(kin, a.readings[2010].exact_q, b.readings[2010].exact_q);
  double peak = 0.0;
  for (std::uint64_t k = 2000; k <= 3500; ++k) {
    ASSERT_EQ(a.recs[k].state, LoopState::kRunning) << k << ": " << to_string(a.recs[k].fault);
    peak = std::max(peak, tip_distance(kin, a.readings[k].exact_q, b.readings[k].exact_q));
  }
  const double after = tip_distance(kin, a.readings[3000].exact_q, b.readings[3000].exact_q);
  std::printf(
      "[ loads    ] 8 V x 10 ms on joint 2: tip off by %.2f mm at its end (model: %.2f..%.2f "
      "mm), peak %.2f mm, %.3f mm 1 s later\n",
      measured * 1e3, lower * 1e3, upper * 1e3, peak * 1e3, after * 1e3);
  EXPECT_GE(measured, 0.95 * lower);  // 5 %: the linearisation about q(2000)
  EXPECT_LE(measured, 1.05 * upper);
  EXPECT_LT(after, 0.05 * peak) << "the arm comes back onto the path";
}

// RMS of the tracking error [m] over ticks from..to.
double rms_etrack(const FiRun& t, std::uint64_t from, std::uint64_t to) {
  double s = 0.0;
  for (std::uint64_t k = from; k <= to; ++k) s += t.recs[k].etrack_m * t.recs[k].etrack_m;
  return std::sqrt(s / static_cast<double>(to - from + 1));
}

// A fault at tick 2000: the records are the unfaulted run's up to it, and the tracking error over
// the next 0.5 s is at least `factor` times the unfaulted run's.
void expect_error_rises_from_tick_2000(const std::string& faults, double factor) {
  const auto cfg = fi_config(faults);
  const auto none = fi_config("[]");
  const FiRun a = fi_run(*cfg, 2500);
  const FiRun b = fi_run(*none, 2500);
  EXPECT_EQ(a.allocations, 0u);
  for (std::uint64_t k = 0; k <= 2000; ++k) {
    ASSERT_EQ(a.recs[k].etrack_m, b.recs[k].etrack_m) << faults << ": tick " << k;
    ASSERT_EQ(a.recs[k].u, b.recs[k].u) << faults << ": tick " << k;
  }
  const double with = rms_etrack(a, 2001, 2500), without = rms_etrack(b, 2001, 2500);
  std::printf("[ loads    ] %s: RMS tracking error over 0.5 s after it %.3f mm, without %.3f mm\n",
              faults.c_str(), with * 1e3, without * 1e3);
  EXPECT_GT(with, factor * without) << faults;
  for (std::uint64_t k = 2001; k <= 2500; ++k) {
    ASSERT_EQ(a.recs[k].state, LoopState::kRunning) << faults << ": tick " << k;
  }
}

TEST(InjectedLoadsOnTheLoop, AmplifierLossRaisesTheTrackingErrorFromItsTick) {
  expect_error_rises_from_tick_2000("[{kind: amplifier_loss, at_s: 2.0, joint: 1, gain: 0.5}]",
                                    5.0);
}

TEST(InjectedLoadsOnTheLoop, PayloadRaisesTheTrackingErrorFromItsTick) {
  expect_error_rises_from_tick_2000(
      "[{kind: payload, at_s: 2.0, joint: 2, theta: [0.0720, 0.0060, 0.0055, 0.0240, 0.0350, "
      "0.0260, 0.0070, 0.0071, 0.0571, 0.0067, 0.0554, 0.0105]}]",
      5.0);
}

}  // namespace
}  // namespace armctl
