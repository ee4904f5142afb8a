// Live gain changes: bumpless at the switch tick, and the configuration swap protocol.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <functional>
#include <vector>

#include "config/config.h"
#include "hal/sim/sim_plant.h"
#include "runtime/control_core.h"
#include "runtime/offline_sim.h"
#include "support/test_support.h"

namespace armctl {
namespace {

using test::shipped_sim_config;

// Runs the sim for `switch_tick` ticks on `a`, then offers `b` and runs `after` more ticks.
// Returns the records of all ticks.
std::vector<TickRecord> run_with_switch(const Config& a, const Config* b, std::uint64_t switch_tick,
                                        std::uint64_t after) {
  SimHal hal(sim_plant_params(a.plant, a.loop.period_s));
  ControlCore core(a, hal);
  core.prime();
  core.command(Command::kStart);
  std::vector<TickRecord> out;
  TickRecord rec;
  for (std::uint64_t k = 0; k < switch_tick + after; ++k) {
    if (b && k == switch_tick) EXPECT_TRUE(core.offer_config(b));
    core.tick(k, rec);
    out.push_back(rec);
  }
  return out;
}

// The run of `a` without a reload (ref) and with `b`, a's copy edited, offered at switch_tick
// (sw), `after` ticks past it.
struct SwitchRuns {
  Config a, b;
  std::vector<TickRecord> ref, sw;
};
SwitchRuns switch_runs(const Config& a, const std::function<void(Config&)>& edit,
                       std::uint64_t switch_tick, std::uint64_t after) {
  SwitchRuns r{a, a, {}, {}};
  edit(r.b);
  r.ref = run_with_switch(r.a, nullptr, switch_tick, after);
  r.sw = run_with_switch(r.a, &r.b, switch_tick, after);
  return r;
}

TEST(Reload, NewIntegralGainKeepsTheOutputExactlyContinuous) {
  const std::uint64_t k = 4000;  // 4 s: tracking, integrator well away from zero
  const auto [a, b, ref, sw] = switch_runs(
      *shipped_sim_config(), [](Config& c) { c.controller.synthetic_velocity.ki << 12.0, 4.0; }, k,
      50);
  ASSERT_TRUE(sw[k].config_applied);
  EXPECT_FALSE(sw[k - 1].config_applied);
  EXPECT_EQ(sw[k].config_version, 2u);
  // xi is rescaled by Ki/Ki' at the swap, so Ki' xi, and with it u, is continuous: the output at
  // the switch tick equals the one without a reload (to rounding).
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(sw[k].u[i], ref[k].u[i], 1e-12);
    const double ki_old = a.controller.synthetic_velocity.ki(i);
    const double ki_new = b.controller.synthetic_velocity.ki(i);
    EXPECT_NEAR(ki_new * sw[k].xi[i], ki_old * ref[k].xi[i], 1e-12);
    EXPECT_NE(sw[k].xi[i], ref[k].xi[i]) << "the state itself was rescaled";
  }
  // And the new gain is in force afterwards: the runs part.
  EXPECT_GT(std::abs(sw[k + 40].u[0] - ref[k + 40].u[0]), 0.0);
}

TEST(Reload, NewFilterGainKeepsTheSyntheticVelocityContinuous) {
  const std::uint64_t k = 3000;
  const auto [a, b, ref, sw] = switch_runs(
      *shipped_sim_config(), [](Config& c) { c.controller.synthetic_velocity.a << 300.0, 700.0; },
      k, 5);
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(sw[k].theta[i], ref[k].theta[i], 1e-9);
    EXPECT_NEAR(sw[k].u[i], ref[k].u[i], 1e-9);
  }
}

TEST(Reload, NewKoStepsTheOutputNoMoreThanItsFirstOrderBound) {
  // Ko enters only through v = ydot_d + Ko tanh(ytilde) (17), so at the switch
  //   |dv| <= |dKo| |tanh(ytilde)| <= |dKo| |ytilde|,   d omega_d = J^-1 dv.
  // u depends on omega_d (57) through M omegadot* (18), C(q, w) w, Fv w and f_cl(w); xidot =
  // -A (x + q) does not depend on it. With |d f_cl/dw| <= 50 max(theta_9..12) (the tanh slope),
  // |dC w/dw| <= 3 theta_2 |w| and the Jdot terms of (18) bounded by 2 (l1 + l2) |J^-1| |w|,
  //   |du| <= (|M| 2 (l1 + l2) |J^-1| |w| + 3 theta_2 |w| + theta_8 + 50 theta_9) |J^-1| |dv|.
  // The test asserts the step stays under that bound; a non-bumpless swap (e.g. resetting xi)
  // steps by Ki' xi, far above it.
  const std::uint64_t k = 5000;
  const auto [a, b, ref, sw] = switch_runs(
      *shipped_sim_config(), [](Config& c) { c.controller.synthetic_velocity.ko << 10.0, 8.0; }, k,
      2);
  const TickRecord& r = sw[k];
  const Vec2 q(r.q[0], r.q[1]);
  const Vec2 ytilde(r.yd[0] - r.y[0], r.yd[1] - r.y[1]);
  const Vec2 w(r.omega_d[0], r.omega_d[1]);
  const Kinematics kin(a.model);
  const Dynamics dyn(a.model.theta);
  const double j_inv = kin.jacobian(q).inverse().norm();
  const double dko = (b.controller.synthetic_velocity.ko - a.controller.synthetic_velocity.ko)
                         .cwiseAbs()
                         .maxCoeff();
  const auto& th = a.model.theta;
  const double dv = dko * ytilde.norm();
  const double lip = dyn.inertia(q).norm() * 2.0 * (kin.l1() + kin.l2()) * j_inv * w.norm() +
                     3.0 * th[1] * w.norm() + th[7] + 50.0 * th[8];
  const double bound = lip * j_inv * dv;
  const double step = Vec2(r.u[0] - ref[k].u[0], r.u[1] - ref[k].u[1]).norm();
  EXPECT_LE(step, bound) << "step " << step << " V, bound " << bound << " V";
  EXPECT_GT(step, 0.0) << "the new Ko must be in force at the switch tick";
  // The bound is small against the output itself: the swap is bumpless in practice.
  const double ki_xi = std::abs(a.controller.synthetic_velocity.ki(0) * r.xi[0]);
  EXPECT_LT(bound, 0.5) << "bound " << bound << " V against Ki' xi = " << ki_xi << " V";
}

TEST(Reload, InverseDynamicsGainsTakeEffectAtTheSwitchTick) {
  Config inverse_dynamics = *shipped_sim_config();
  inverse_dynamics.controller.type = ControllerKind::kInverseDynamics;
  const std::uint64_t k = 2500;
  const auto [a, b, ref, sw] = switch_runs(
      inverse_dynamics, [](Config& c) { c.controller.inverse_dynamics.kp << 150.0, 150.0; }, k, 2);
  EXPECT_NEAR(sw[k - 1].u[0], ref[k - 1].u[0], 1e-15);
  EXPECT_NE(sw[k].u[0], ref[k].u[0]);
}

}  // namespace
}  // namespace armctl
