// The loads plant.faults puts on the simulated arm itself: an external torque (a push, a
// collision), a payload (the plant's theta changes) and an amplifier loss (a joint's drive
// scaled). On the SimHal alone: each acts from exactly its tick, by exactly what the model says.
// On the control core over the sim backend: a push moves the tip off the path by an amount the
// model bounds, the arm comes back, and a payload or an amplifier loss raises the tracking error
// from its tick on and not before.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <cstdio>
#include <functional>
#include <vector>

#include "hal/sim/sim_config.h"
#include "hal/sim/sim_plant.h"
#include "model/dynamics.h"
#include "model/kinematics.h"
#include "runtime/control_core.h"
#include "support/alloc_counter.h"
#include "support/sim_faults.h"

namespace armctl {
namespace {

using Eigen::Vector2d;

// The exact state after each tick's on_tick.
struct PlantTrack {
  std::vector<Vector2d> q, qdot;
};

// Ticks 0..n of a SimHal enabled at tick 0 and commanded u every tick; `each` (if given) runs
// after the tick's on_tick and may change the plant or the command.
PlantTrack drive_plant(SimHal& hal, Vector2d u, std::uint64_t n,
                       const std::function<void(std::uint64_t, SimHal&, Vector2d&)>& each = {}) {
  PlantTrack t;
  HalReading r;
  for (std::uint64_t k = 0; k <= n; ++k) {
    hal.on_tick(k);
    if (k == 0) EXPECT_EQ(hal.set_enable(true), HalStatus::kOk);
    if (each) each(k, hal, u);
    EXPECT_EQ(hal.read(r), HalStatus::kOk);
    t.q.push_back(r.exact_q);
    t.qdot.push_back(r.exact_qdot);
    EXPECT_EQ(hal.write(u), HalStatus::kOk);
  }
  return t;
}

SimPlantParams params_with(const SimFault& f) {
  SimPlantParams p;
  p.faults[0] = f;
  p.fault_count = 1;
  return p;
}

const Vector2d kDriveV{1.0, 0.5};

TEST(InjectedLoads, ExternalTorqueActsFromItsTickForExactlyItsDuration) {
  SimFault push;
  push.kind = SimFaultKind::kExternalTorque;
  push.at_periods = 100;
  push.duration_periods = 50;
  push.joint = 0;
  push.torque_V = 2.0;
  SimHal pushed(params_with(push));
  SimHal plain{SimPlantParams{}};
  std::vector<double> seen(301, 0.0);
  const PlantTrack a = drive_plant(pushed, kDriveV, 300, [&seen](auto k, SimHal& h, Vector2d&) {
    // The torque of the period that ended at this tick.
    if (k > 0) seen[k - 1] = h.plant().external_torque()(0);
  });
  const PlantTrack b = drive_plant(plain, kDriveV, 300);
  for (std::uint64_t k = 0; k < 300; ++k) {
    EXPECT_EQ(seen[k], k >= 100 && k < 150 ? 2.0 : 0.0) << "period " << k;
  }
  EXPECT_EQ(a.q[100], b.q[100]) << "the push acts from tick 100 on";
  EXPECT_NE(a.q[101], b.q[101]);
  // Exactly the plant pushed by hand over the periods 100..149.
  SimHal by_hand{SimPlantParams{}};
  const PlantTrack c = drive_plant(by_hand, kDriveV, 300, [](auto k, SimHal& h, Vector2d&) {
    if (k == 100) h.plant().set_external_torque({2.0, 0.0});
    if (k == 150) h.plant().set_external_torque({0.0, 0.0});
  });
  EXPECT_EQ(a.q, c.q);
  EXPECT_EQ(a.qdot, c.qdot);
  // The first pushed period starts from the same state in both: its velocity change differs by
  // the model's M-bar(q)^-1 tau T, to within the states' drift over one period.
  const Dynamics dyn(kPaperTheta);
  const double period_s = SimPlantParams{}.period_s;
  const Vector2d predicted = dyn.inertia(a.q[100]).inverse() * Vector2d(2.0 * period_s, 0.0);
  const Vector2d got = a.qdot[101] - b.qdot[101];
  EXPECT_NEAR(got(0), predicted(0), 0.01 * std::abs(predicted(0)));
  EXPECT_NEAR(got(1), predicted(1), 0.01 * std::abs(predicted(1)));
}

TEST(InjectedLoads, APushAddsAfterTheDASaturation) {
  // 50 V saturates at 10 V; the push adds 2 V to that: the arm gets 12 V, as a plant with a
  // 20 V D/A given 12 V does.
  SimPlant pushed{SimPlantParams{}};
  pushed.set_external_torque({2.0, 0.0});
  pushed.step({50.0, 0.0});
  SimPlantParams wide;
  wide.u_limit_V = 20.0;
  SimPlant twelve(wide);
  twelve.step({12.0, 0.0});
  EXPECT_EQ(pushed.qdot(), twelve.qdot());
  EXPECT_EQ(pushed.applied_u(), Vector2d(10.0, 0.0)) << "applied_u is the D/A's output";
}

TEST(InjectedLoads, AmplifierLossScalesTheDriveFromItsTickUntilDisabled) {
  SimFault loss;
  loss.kind = SimFaultKind::kAmplifierLoss;
  loss.at_periods = 100;
  loss.joint = 1;
  loss.gain = 0.5;
  SimHal lossy(params_with(loss));
  std::vector<double> gain(301, 0.0);
  const PlantTrack a = drive_plant(lossy, kDriveV, 300, [&gain](auto k, SimHal& h, Vector2d&) {
    if (k > 0) gain[k - 1] = h.plant().drive_gain()(1);
  });
  for (std::uint64_t k = 0; k < 300; ++k) EXPECT_EQ(gain[k], k >= 100 ? 0.5 : 1.0) << k;
  // The same as a full amplifier given half the command on joint 2 from tick 100 on.
  SimHal halved{SimPlantParams{}};
  const PlantTrack b = drive_plant(halved, kDriveV, 300, [](auto k, SimHal&, Vector2d& u) {
    if (k == 100) u(1) *= 0.5;
  });
  EXPECT_EQ(a.q, b.q);
  EXPECT_EQ(a.qdot, b.qdot);
  SimHal plain{SimPlantParams{}};
  const PlantTrack c = drive_plant(plain, kDriveV, 300);
  EXPECT_EQ(a.q[100], c.q[100]);
  EXPECT_NE(a.q[101](1), c.q[101](1));
  // Disabling the amplifier ends the loss; the next start re-arms it at_s later.
  ASSERT_EQ(lossy.set_enable(false), HalStatus::kOk);
  EXPECT_EQ(lossy.plant().drive_gain(), Vector2d::Ones());
  ASSERT_EQ(lossy.set_enable(true), HalStatus::kOk);
  lossy.on_tick(400);
  EXPECT_EQ(lossy.plant().drive_gain(), Vector2d::Ones());
  lossy.on_tick(402);
  EXPECT_EQ(lossy.plant().drive_gain()(1), 0.5) << "re-armed at the enable (period 300) + 100";
}

// Table 1 with a mass on link 2: the inertial parameters theta_1..6 larger, friction the same.
constexpr ThetaVector kLoadedTheta = {0.0720, 0.0060, 0.0055, 0.0240, 0.0350, 0.0260,
                                      0.0070, 0.0071, 0.0571, 0.0067, 0.0554, 0.0105};

TEST(InjectedLoads, PayloadChangesTheDynamicsFromItsTick) {
  SimFault payload;
  payload.kind = SimFaultKind::kPayload;
  payload.at_periods = 100;
  payload.theta = kLoadedTheta;
  SimHal loaded(params_with(payload));
  const PlantTrack a = drive_plant(loaded, kDriveV, 200);
  const double period_s = SimPlantParams{}.period_s;
  const Dynamics plain(kPaperTheta), heavy(kLoadedTheta);
  // One period's velocity change against each model's acceleration at its start (the ZOH u).
  const auto one_period = [&a, period_s](std::uint64_t k, const Dynamics& d) {
    const Vector2d predicted = d.acceleration(a.q[k], a.qdot[k], kDriveV) * period_s;
    return ((a.qdot[k + 1] - a.qdot[k]) - predicted).norm() / predicted.norm();
  };
  EXPECT_LT(one_period(99, plain), 0.01);
  EXPECT_GT(one_period(99, heavy), 0.2);
  EXPECT_LT(one_period(100, heavy), 0.01) << "the payload acts from tick 100";
  EXPECT_GT(one_period(100, plain), 0.2);
  EXPECT_EQ(loaded.plant().dynamics().theta(), kLoadedTheta);
  // The mass stays on the arm when the amplifier is disabled; the next start begins without it.
  ASSERT_EQ(loaded.set_enable(false), HalStatus::kOk);
  EXPECT_EQ(loaded.plant().dynamics().theta(), kLoadedTheta);
  ASSERT_EQ(loaded.set_enable(true), HalStatus::kOk);
  EXPECT_EQ(loaded.plant().dynamics().theta(), kPaperTheta);
}

// The control core on the sim backend, started at tick 0: every tick's record and the arm's
// exact posture after it.
struct CoreTrack {
  std::vector<TickRecord> recs;
  std::vector<Vector2d> q;
  std::size_t allocations = 0;
};

CoreTrack run_core(const Config& cfg, std::uint64_t n) {
  SimHal sim(sim_plant_params(cfg.plant, cfg.loop.period_s));
  ControlCore core(cfg, sim, &sim);
  core.prime();
  CoreTrack t;
  t.recs.reserve(n + 1);
  t.q.reserve(n + 1);
  TickRecord rec;
  const std::size_t before = test::allocations_on_this_thread();
  core.command(Command::kStart);
  for (std::uint64_t k = 0; k <= n; ++k) {
    core.tick(k, rec);
    t.recs.push_back(rec);
    t.q.push_back(sim.plant().q());
  }
  t.allocations = test::allocations_on_this_thread() - before;
  return t;
}

// The tip's displacement [m] after a push tau [V] of duration_s on the arm at q, by the model
// (43) linearised about q: M-bar dq'' = tau - Kv dq' - Kq dq. Kv = Kq = 0 is no reaction (the
// most the push can do); the synthetic-velocity law (57) with no filter lag and no quantisation
// reacts at most with Kv = Kp' + M-bar Ko (the feedback on xi-dot and omega_d's inertial term)
// and Kq = Kp' Ko + Ki' (the position loop (17) through Kp' and the integral).
double pushed_tip_m(const Kinematics& kin, const Dynamics& dyn, const Vector2d& q,
                    const Vector2d& tau, double duration_s, const Mat2& kv, const Mat2& kq) {
  const Mat2 m_inv = dyn.inertia(q).inverse();
  Vector2d dq = Vector2d::Zero(), dv = Vector2d::Zero();
  constexpr int kSteps = 10000;
  const double h = duration_s / kSteps;
  for (int i = 0; i < kSteps; ++i) {  // semi-implicit Euler, h = 1 us
    dv += h * m_inv * (tau - kv * dv - kq * dq);
    dq += h * dv;
  }
  return (kin.forward(q + dq) - kin.forward(q)).norm();
}

double tip_distance(const Kinematics& kin, const Vector2d& a, const Vector2d& b) {
  return (kin.forward(a) - kin.forward(b)).norm();
}

TEST(InjectedLoadsOnTheLoop, APushMovesTheTipByWhatTheModelBoundsAndTheArmComesBack) {
  const auto cfg = test::fi_config(
      "[{kind: external_torque, at_s: 2.0, joint: 2, torque_V: 8, duration_s: 0.01}]");
  const auto none = test::fi_config("[]");
  const CoreTrack a = run_core(*cfg, 3500);
  const CoreTrack b = run_core(*none, 3500);
  EXPECT_EQ(a.allocations, 0u);
  for (std::uint64_t k = 0; k <= 2000; ++k) ASSERT_EQ(a.q[k], b.q[k]) << k;
  EXPECT_NE(a.q[2001], b.q[2001]);
  const Kinematics kin(cfg->model);
  const Dynamics dyn(cfg->plant.theta);
  const auto& g = cfg->controller.synthetic_velocity;
  const Mat2 m = dyn.inertia(a.q[2000]);
  const Mat2 kv = Mat2(g.kp.asDiagonal()) + m * g.ko.asDiagonal();
  const Mat2 kq = Mat2((g.kp.cwiseProduct(g.ko) + g.ki).asDiagonal());
  const Vector2d tau(0.0, 8.0);
  const double upper = pushed_tip_m(kin, dyn, a.q[2000], tau, 0.01, Mat2::Zero(), Mat2::Zero());
  const double lower = pushed_tip_m(kin, dyn, a.q[2000], tau, 0.01, kv, kq);
  const double measured = tip_distance(kin, a.q[2010], b.q[2010]);
  double peak = 0.0;
  for (std::uint64_t k = 2000; k <= 3500; ++k) {
    ASSERT_EQ(a.recs[k].state, LoopState::kRunning) << k << ": " << to_string(a.recs[k].fault);
    peak = std::max(peak, tip_distance(kin, a.q[k], b.q[k]));
  }
  const double after = tip_distance(kin, a.q[3000], b.q[3000]);
  std::printf(
      "[ loads    ] 8 V x 10 ms on joint 2: tip off by %.2f mm at its end (model: %.2f..%.2f "
      "mm), peak %.2f mm, %.3f mm 1 s later\n",
      measured * 1e3, lower * 1e3, upper * 1e3, peak * 1e3, after * 1e3);
  EXPECT_GE(measured, 0.95 * lower);  // 5 %: the linearisation about q(2000)
  EXPECT_LE(measured, 1.05 * upper);
  EXPECT_LT(after, 0.05 * peak) << "the arm comes back onto the path";
}

// RMS of the tracking error [m] over ticks from..to.
double rms_etrack(const CoreTrack& t, std::uint64_t from, std::uint64_t to) {
  double s = 0.0;
  for (std::uint64_t k = from; k <= to; ++k) s += t.recs[k].etrack_m * t.recs[k].etrack_m;
  return std::sqrt(s / static_cast<double>(to - from + 1));
}

// A fault at tick 2000: the records are the unfaulted run's up to it, and the tracking error over
// the next 0.5 s is at least `factor` times the unfaulted run's.
void expect_error_rises_from_tick_2000(const std::string& faults, double factor) {
  const auto cfg = test::fi_config(faults);
  const auto none = test::fi_config("[]");
  const CoreTrack a = run_core(*cfg, 2500);
  const CoreTrack b = run_core(*none, 2500);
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
