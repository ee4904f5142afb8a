// The two controllers: the discrete filter (15)-(16) of the synthetic-velocity controller, its
// reset and bumpless gain change, the Euler difference (56) of inverse dynamics, the closed loop
// on the simulated rig (Section 4.5), and zero allocation on every real-time path.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <limits>
#include <string>

#include "config/config.h"
#include "control/inverse_dynamics.h"
#include "control/synthetic_velocity.h"
#include "hal/sim/sim_plant.h"
#include "runtime/control_core.h"
#include "runtime/offline_sim.h"
#include "support/alloc_counter.h"
#include "support/test_support.h"

namespace armctl {
namespace {

using test::kEps;
using test::shipped_sim_config;

constexpr double kT = 1e-3;  // [s]
const Vec2 kQ0(M_PI / 4.0, M_PI / 2.0);

// The filter alone: with a motionless reference (v0 = 0) and Ko = 0 the secondary loop gives
// omega_d = 0 and omegadot_d* = 0, so theta is the filter's response to q only.
SyntheticVelocityController filter_only(const Vec2& a) {
  SyntheticVelocityGains g;
  g.ko = Vec2::Zero();
  g.a = a;
  return SyntheticVelocityController(RigParams{}, g, kT);
}

// The reference the controllers are handed: the paper's circle (49) at t (the shipped config's),
// or, still, its top point at rest.
ControlInput input(double t, const Vec2& q, bool still = false) {
  ControlInput in;
  const CircleParams circle;
  in.ref = still ? CartesianReference{circle.centre_m + Vec2(0.0, circle.radius_m), Vec2::Zero(),
                                      Vec2::Zero()}
                 : CircleTrajectory(circle).at(t);
  in.q = q;
  return in;
}

// --- The discrete filter -----------------------------------------------------------------------
//
// Forward Euler, x[k+1] = x[k] - T theta[k], theta[k] = omega_d[k] + a (x[k] + q[k]), gives
//   theta[k+1] = (1 - aT) theta[k] + a (q[k+1] - q[k]) + (omega_d[k+1] - omega_d[k]).   (*)
// For omega_d = 0 and a ramp q[k] = q0 + v k T: theta[k] = v (1 - (1 - aT)^k) -> v exactly, with
// no bias (a ZOH-exact filter would give aT / (1 - exp(-aT)) v = 1.27 v at aT = 0.5).

TEST(SyntheticVelocityFilter, RampConvergesToTheVelocityWithoutBias) {
  for (const double a : {500.0, 1000.0, 1900.0}) {  // aT = 0.5, 1, 1.9 (stable for aT < 2)
    SyntheticVelocityController c = filter_only(Vec2(a, a));
    const Vec2 v(0.8, -2.5);  // [rad/s]
    c.reset(input(0.0, kQ0, true));
    ControlOutput out;
    for (int k = 0; k <= 600; ++k) {
      c.step(input(k * kT, kQ0 + v * (k * kT), true), out);
      if (k == 0) {
        EXPECT_LE(out.theta.cwiseAbs().maxCoeff(), 1e-12);
      }
      if (k == 1) {
        // theta[1] = a (q[1] - q[0]) = aT v: one step of (*).
        EXPECT_NEAR(out.theta(0), a * kT * v(0), 1e-9);
      }
    }
    ASSERT_TRUE(out.ok);
    // |1 - aT|^600 < 1e-27: only rounding remains.
    EXPECT_LT(std::abs(out.theta(0) / v(0) - 1.0), 1e-9) << "a = " << a;
    EXPECT_LT(std::abs(out.theta(1) / v(1) - 1.0), 1e-9) << "a = " << a;
  }
}

TEST(SyntheticVelocityFilter, RecursionHoldsWithTheFullSecondaryLoop) {
  // With the paper's circle and gains, omega_d moves; (*) must hold sample by sample.
  const auto cfg = shipped_sim_config();
  ASSERT_TRUE(cfg);
  SyntheticVelocityController c(cfg->model, cfg->controller.synthetic_velocity, kT);
  const Vec2 a = cfg->controller.synthetic_velocity.a;
  c.reset(input(0.0, kQ0));
  ControlOutput prev, out;
  Vec2 q_prev = kQ0;
  for (int k = 0; k < 500; ++k) {
    const Vec2 q = kQ0 + Vec2(0.3 * std::sin(3.0 * k * kT), -0.2 * std::sin(5.0 * k * kT));
    c.step(input(k * kT, q), out);
    ASSERT_TRUE(out.ok);
    if (k > 0) {
      const Vec2 pred = (Vec2::Ones() - kT * a).cwiseProduct(prev.theta) +
                        a.cwiseProduct(q - q_prev) + (out.omega_d - prev.omega_d);
      // Rounding: a (x + q) with |x|, |q| < 3 loses ~ a eps 3 per sample.
      EXPECT_LE((out.theta - pred).cwiseAbs().maxCoeff(), 10.0 * a.maxCoeff() * kEps * 3.0);
    }
    prev = out;
    q_prev = q;
  }
}

// A sinusoid q[k] = q0 + Q sin(W k T). From (*) with omega_d = 0 the z-transfer from q to theta
// is the forward-Euler image (s -> (z - 1)/T) of a s / (s + a):
//   H(z) = a (z - 1) / (z - 1 + aT),
// so in steady state theta[k] = Im(H(e^{jWT}) Q e^{jWkT}). Relative to qdot = Q W cos(W k T) the
// gain is G = H / (jW). Expanding z^-1 = e^{-jWT} to second order,
//   G ~ a e^{-jWT/2} / (a + jW (1 - aT)),
// i.e. at low frequency a first-order lag with group delay 1/a - T/2 (1.5 ms at a = 500 1/s,
// T = 1 ms; the continuous a/(s + a) would lag 1/a = 2 ms) and unit gain.
TEST(SyntheticVelocityFilter, SinusoidFollowsQdotWithThePredictedLag) {
  const double a = 500.0;
  const double amp = 0.2;               // [rad]
  for (const double w : {6.0, 60.0}) {  // [rad/s]: the circle's rate, and ten times it
    SyntheticVelocityController c = filter_only(Vec2(a, a));
    c.reset(input(0.0, kQ0, true));
    const std::complex<double> z = std::polar(1.0, w * kT);
    const std::complex<double> h = a * (z - 1.0) / (z - 1.0 + a * kT);
    const std::complex<double> g = h / std::complex<double>(0.0, w);
    const double delay = -std::arg(g) / w;  // [s]
    double worst_exact = 0.0, worst_delayed = 0.0;
    ControlOutput out;
    for (int k = 0; k < 3000; ++k) {
      const double t = k * kT;
      c.step(input(t, kQ0 + Vec2(amp * std::sin(w * t), -amp * std::sin(w * t)), true), out);
      if (k < 200) continue;  // transient (1 - aT)^200 = 6e-61
      const double expected = std::imag(h * amp * std::polar(1.0, w * t));
      worst_exact = std::max(worst_exact, std::abs(out.theta(0) - expected));
      EXPECT_NEAR(out.theta(1), -out.theta(0), 1e-12);
      const double delayed = amp * w * std::cos(w * (t - (1.0 / a - kT / 2.0)));
      worst_delayed = std::max(worst_delayed, std::abs(out.theta(0) - delayed));
    }
    EXPECT_LT(worst_exact, 1e-9 * amp * w) << "w = " << w;
    // The second-order expansion: delay 1/a - T/2 and unit gain, up to O((w/a)^2) relative.
    const double r2 = (w / a) * (w / a) + (w * kT) * (w * kT);
    EXPECT_NEAR(delay, 1.0 / a - kT / 2.0, 1.0 / a * r2) << "w = " << w;
    EXPECT_NEAR(std::abs(g), 1.0, r2) << "w = " << w;
    EXPECT_LT(worst_delayed, amp * w * 2.0 * r2) << "w = " << w;
  }
}

TEST(SyntheticVelocityController, ResetMakesThetaZeroAtTheStart) {
  const auto cfg = shipped_sim_config();
  ASSERT_TRUE(cfg);
  const SyntheticVelocityGains& g = cfg->controller.synthetic_velocity;
  SyntheticVelocityController c(cfg->model, g, kT);
  // theta = omega_d + a (x + q) with x = -q - omega_d / a: rounding ~ a eps |q|.
  const double tol = 10.0 * g.a.maxCoeff() * kEps * 3.0;
  ControlOutput out;
  c.reset(input(0.0, kQ0));
  c.step(input(0.0, kQ0), out);
  ASSERT_TRUE(out.ok);
  EXPECT_LE(out.theta.cwiseAbs().maxCoeff(), tol);
  EXPECT_EQ(out.xi, Vec2::Zero());
  EXPECT_GT(out.omega_d.norm(), 1.0);  // the start is far from the circle: omega_d is large
  // x(0) = -q(0) - A^-1 omega_d(0, q(0)) (docs/paper-notes.md item 5).
  // (The step has already advanced x by -T theta(0) ~ 0.)
  // Reset again elsewhere, after the states have moved.
  for (int k = 1; k < 300; ++k) c.step(input(k * kT, kQ0 + Vec2(0.001 * k, 0.0)), out);
  EXPECT_GT(c.integrator_state().norm(), 1e-4);
  const Vec2 q1(0.5, 1.8);
  c.reset(input(0.3, q1));
  EXPECT_EQ(c.integrator_state(), Vec2::Zero());
  c.step(input(0.3, q1), out);
  ASSERT_TRUE(out.ok);
  EXPECT_LE(out.theta.cwiseAbs().maxCoeff(), tol);
  EXPECT_NEAR((c.filter_state() + q1 + out.omega_d.cwiseQuotient(g.a)).norm(), 0.0, tol * kT);
}

TEST(SyntheticVelocityController, SetGainsIsBumpless) {
  // Ki' xi and theta are continuous across the change: at the next measurement the new
  // controller gives the same theta, the same Ki' xi and (Kp unchanged) the same u.
  const auto cfg = shipped_sim_config();
  ASSERT_TRUE(cfg);
  const SyntheticVelocityGains g1 = cfg->controller.synthetic_velocity;
  SyntheticVelocityController c1(cfg->model, g1, kT);
  c1.reset(input(0.0, kQ0));
  ControlOutput out;
  Vec2 q = kQ0;
  int k = 0;
  for (; k < 400; ++k) {
    q = kQ0 + Vec2(0.2 * std::sin(4.0 * k * kT), 0.1 * std::sin(7.0 * k * kT));
    c1.step(input(k * kT, q), out);
  }
  SyntheticVelocityController c2 = c1;
  SyntheticVelocityGains g2 = g1;
  g2.ki = Vec2(16.0, 3.0);
  g2.a = Vec2(800.0, 300.0);
  c2.set_gains(g2);
  // Taken at the start of the next step, with that step's q (x' depends on it).
  EXPECT_EQ(c2.gains().ki, g1.ki);
  ASSERT_GT(c1.integrator_state().cwiseAbs().minCoeff(), 1e-5);  // the change matters
  const Vec2 kixi_before = g1.ki.cwiseProduct(c1.integrator_state());

  ControlOutput o1, o2;
  q += Vec2(3e-3, -2e-3);  // the next measurement: the rescaling uses it, not the last one
  c1.step(input(k * kT, q), o1);
  c2.step(input(k * kT, q), o2);
  ASSERT_TRUE(o1.ok && o2.ok);
  EXPECT_EQ(c2.gains().ki, g2.ki);
  EXPECT_NE(c2.integrator_state(), c1.integrator_state());
  // Ki' xi is continuous: the step used Ki' xi' = Ki xi, then both integrated the same xidot,
  // so afterwards Ki' xi2 - Ki xi1 = T (Ki' - Ki) xidot exactly (to rounding).
  const Vec2 xidot1 = o1.omega_d - o1.theta;
  const Vec2 kixi1 = g1.ki.cwiseProduct(c1.integrator_state());
  const Vec2 kixi2 = g2.ki.cwiseProduct(c2.integrator_state());
  EXPECT_LE((kixi2 - kixi1 - kT * (g2.ki - g1.ki).cwiseProduct(xidot1)).cwiseAbs().maxCoeff(),
            1e-12 + 8.0 * kEps * kixi_before.cwiseAbs().maxCoeff());
  // theta = omega_d + a (x + q) and x' = a (x + q) / a' - q: rounding ~ a eps |q| each.
  const double tol_theta = 10.0 * 800.0 * kEps * 3.0;
  EXPECT_LE((o1.theta - o2.theta).cwiseAbs().maxCoeff(), tol_theta);
  EXPECT_LE((o1.u - o2.u).cwiseAbs().maxCoeff(), g1.kp.maxCoeff() * tol_theta + 1e-12);

  // With Kp changed too, u moves only by (Kp' - Kp) xidot.
  SyntheticVelocityController c3 = c1;
  SyntheticVelocityController c4 = c1;
  SyntheticVelocityGains g3 = g1;
  g3.kp = Vec2(1.6, 0.4);
  c4.set_gains(g3);
  ControlOutput o3, o4;
  c3.step(input((k + 1) * kT, q), o3);
  c4.step(input((k + 1) * kT, q), o4);
  const Vec2 xidot = o3.omega_d - o3.theta;
  EXPECT_LE((o4.u - o3.u - (g3.kp - g1.kp).cwiseProduct(xidot)).cwiseAbs().maxCoeff(), 1e-10);
}

// --- Inverse dynamics: the Euler difference (56) -----------------------------------------------

TEST(InverseDynamicsController, UsesTheEulerDifferenceOrTheExactVelocity) {
  const auto cfg = shipped_sim_config();
  ASSERT_TRUE(cfg);
  InverseDynamicsController c(cfg->model, cfg->controller.inverse_dynamics, kT);
  ControlOutput out;
  c.reset(input(0.0, kQ0));
  c.step(input(0.0, kQ0), out);
  ASSERT_TRUE(out.ok);
  EXPECT_EQ(out.qdot_est, Vec2::Zero());  // starts at rest: q[-1] = q[0]
  const Vec2 dq(2e-4, -3e-4);
  c.step(input(kT, kQ0 + dq), out);
  EXPECT_LE((out.qdot_est - dq / kT).cwiseAbs().maxCoeff(), 1e-12);
  ControlInput in = input(2 * kT, kQ0 + dq);
  in.has_exact_qdot = true;
  in.exact_qdot = Vec2(0.25, -0.5);
  c.step(in, out);
  EXPECT_EQ(out.qdot_est, in.exact_qdot);
  // q_d is the inverse kinematics of y_d.
  Vec2 qd;
  ASSERT_TRUE(
      Kinematics(cfg->model).inverse(CircleTrajectory(cfg->trajectory.circle()).at(2 * kT).y, qd));
  EXPECT_LE((out.qd - qd).norm(), 1e-15);
}

TEST(InverseDynamicsController, ReproducesTheModelOnTheReference) {
  // On the reference (q = q_d, qdot = qdot_d), u is the model's torque for qddot_d.
  const auto cfg = shipped_sim_config();
  ASSERT_TRUE(cfg);
  InverseDynamicsController c(cfg->model, cfg->controller.inverse_dynamics, kT);
  const Kinematics kin(cfg->model);
  const Dynamics dyn(cfg->model.theta);
  const CartesianReference ref = CircleTrajectory(cfg->trajectory.circle()).at(0.4);
  JointReference jr;
  ASSERT_TRUE(joint_reference(kin, ref.y, ref.ydot, ref.yddot, jr));
  ControlInput in = input(0.4, jr.q);
  in.has_exact_qdot = true;
  in.exact_qdot = jr.qdot;
  c.reset(in);
  ControlOutput out;
  c.step(in, out);
  ASSERT_TRUE(out.ok);
  const Vec2 u = dyn.inertia(jr.q) * jr.qddot + dyn.nonlinear_terms(jr.q, jr.qdot);
  EXPECT_LE((out.u - u).cwiseAbs().maxCoeff(), 1e-12);
}

// --- Closed loop on the simulated rig (run_offline, 10 s, contour statistics after 2 s) --------

SimulationResult simulate(const Config& base, ControllerKind kind, int counts,
                          bool exact_velocity = false, double period_s = 0.0) {
  Config cfg = base;
  cfg.controller.type = kind;
  cfg.plant.counts_per_rev = counts;
  if (period_s > 0.0) cfg.loop.period_s = period_s;
  SimulationOptions opt;
  opt.exact_velocity = exact_velocity;
  SimulationResult r = run_offline(cfg, opt);  // not const: returned (moved)
  EXPECT_EQ(r.fault, FaultCode::kNone) << to_string(kind) << " faulted at " << r.fault_t_s;
  EXPECT_EQ(r.ticks,
            static_cast<std::uint64_t>(std::llround(opt.duration_s / cfg.loop.period_s)) + 1);
  return r;
}

TEST(ClosedLoop, BothControllersTrackWithExactPositions) {
  // Bound: 0.2 mm peak to peak, a tenth of the paper's best experimental figure (2.2 mm).
  // Found: 0.104 mm (synthetic velocity), 0.086 mm (inverse dynamics with the Euler velocity).
  const auto cfg = shipped_sim_config();
  ASSERT_TRUE(cfg);
  for (const ControllerKind kind :
       {ControllerKind::kSyntheticVelocity, ControllerKind::kInverseDynamics}) {
    const SimulationResult r = simulate(*cfg, kind, 0);
    EXPECT_LT(r.contour_pp_m, 2e-4) << to_string(kind);
    EXPECT_LT(r.contour_rms_m, 1.5e-4) << to_string(kind);
    EXPECT_LT(r.max_abs_u_V, 10.0) << to_string(kind);
    RecordProperty(std::string(to_string(kind)) + "_exact_pp_m", std::to_string(r.contour_pp_m));
  }
}

TEST(ClosedLoop, SyntheticVelocityBeatsInverseDynamicsUnderQuantisation) {
  // Found: 2000 counts/rev 0.86 mm vs 4.27 mm; 8000 counts/rev 0.28 mm vs 0.52 mm.
  const auto cfg = shipped_sim_config();
  ASSERT_TRUE(cfg);
  for (const int counts : {2000, 8000}) {
    const SimulationResult sv = simulate(*cfg, ControllerKind::kSyntheticVelocity, counts);
    const SimulationResult id = simulate(*cfg, ControllerKind::kInverseDynamics, counts);
    EXPECT_LT(sv.contour_pp_m, id.contour_pp_m) << counts << " counts/rev";
    EXPECT_LT(sv.contour_pp_m, 0.0022) << "no worse than the paper's experiment";
    RecordProperty("sv_pp_m_" + std::to_string(counts), std::to_string(sv.contour_pp_m));
    RecordProperty("id_pp_m_" + std::to_string(counts), std::to_string(id.contour_pp_m));
  }
}

TEST(ClosedLoop, InverseDynamicsWithExactVelocityIsExactUpToTheSampling) {
  // With the model exact, the positions exact and the true qdot, inverse dynamics leaves only
  // the sampled-data error: u is computed from the state at kT and held for T (ZOH), a half
  // sample of delay on a reference whose jerk is r0 w^3 = 10.8 m/s^3; the resulting error is
  // ~ (T/2) jerk / Kp ~ 5e-5 m at T = 1 ms, and proportional to T. A model or derivative error
  // would not vanish with T. Found: 66.0, 32.7 um at T = 1, 0.5 ms, extrapolating to 0.5 um.
  const auto cfg = shipped_sim_config();
  ASSERT_TRUE(cfg);
  const SimulationResult r1 = simulate(*cfg, ControllerKind::kInverseDynamics, 0, true);
  const SimulationResult r2 =
      simulate(*cfg, ControllerKind::kInverseDynamics, 0, true, cfg->loop.period_s / 2.0);
  EXPECT_LT(r1.contour_pp_m, 1e-4);
  EXPECT_NEAR(r2.contour_pp_m / r1.contour_pp_m, 0.5, 0.05);
  // Richardson extrapolation to T -> 0 (first order): 2 e(T/2) - e(T).
  EXPECT_LT(std::abs(2.0 * r2.contour_pp_m - r1.contour_pp_m), 1e-6);
  RecordProperty("pp_T", std::to_string(r1.contour_pp_m));
  RecordProperty("pp_T_half", std::to_string(r2.contour_pp_m));
}

// --- No allocation on the real-time paths after warm-up --------------------------------------

TEST(RealTime, NoAllocationAfterWarmUp) {
  ARMCTL_SKIP_IF_ALLOCATIONS_UNCOUNTED();
  const auto cfg = shipped_sim_config();
  ASSERT_TRUE(cfg);
  SyntheticVelocityController sv(cfg->model, cfg->controller.synthetic_velocity, kT);
  InverseDynamicsController id(cfg->model, cfg->controller.inverse_dynamics, kT);
  SimPlantParams pp = sim_plant_params(cfg->plant, cfg->loop.period_s);
  pp.noise_std_rad = 1e-5;  // exercise the noise path too
  SimPlant plant(pp);
  SimHal hal(pp);
  const Config& core_cfg = *cfg;
  SimHal core_hal(sim_plant_params(core_cfg.plant, core_cfg.loop.period_s));
  ControlCore core(core_cfg, core_hal);
  core.prime();
  core.command(Command::kStart);

  ControlOutput out;
  HalReading m;
  TickRecord rec;
  const auto run = [&](int from, int to) {
    for (int k = from; k < to; ++k) {
      plant.measure(m);
      sv.step(input(k * kT, m.q), out);
      id.step(input(k * kT, m.q), out);
      plant.step(out.u);
      hal.on_tick(static_cast<std::uint64_t>(k));
      (void)hal.read(m);
      (void)hal.write(out.u);
      core.tick(static_cast<std::uint64_t>(k), rec);
    }
  };
  sv.reset(input(0.0, pp.q0_rad));
  id.reset(input(0.0, pp.q0_rad));
  run(0, 10);  // warm-up
  const std::size_t before = test::allocations_on_this_thread();
  run(10, 2010);
  const std::size_t after = test::allocations_on_this_thread();
  EXPECT_EQ(after - before, 0u);
  EXPECT_EQ(rec.state, LoopState::kRunning);
  // The counter does count: a heap allocation on this thread is seen.
  const std::size_t c0 = test::allocations_on_this_thread();
  void* p = ::operator new(16);  // a call, not a new-expression: cannot be elided
  ::operator delete(p);
  EXPECT_EQ(test::allocations_on_this_thread() - c0, 1u);
}

}  // namespace
}  // namespace armctl
