// The simulated rig (hal/sim): passivity of the integrated model, RK4 convergence, encoder
// quantisation, D/A saturation and deterministic noise.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <string>
#include <vector>

#include "config/config.h"
#include "hal/sim/sim_plant.h"
#include "runtime/offline_sim.h"
#include "support/test_support.h"

namespace armctl {
namespace {

using test::shipped_sim_config;

using Eigen::Vector2d;

// --- Energy ------------------------------------------------------------------------------------
//
// M-bar = K^-1 M with K = diag(k1, k2) the motor constants, so each row of M-bar is the physical
// row divided by its own k_i. A physical two-link arm without gravity has
//   M = [a + 2 b c2, d + b c2; d + b c2, e],  C = [-b s2 qd2, -b s2 (qd1 + qd2); b s2 qd1, 0]
// (C from the Christoffel symbols), hence M-bar's row 1 is (a, b, d) / k1 -> theta1, theta2,
// theta3 and row 2 is (d, b, e) / k2 -> theta4, theta5, theta6. Consistency needs one ratio
// k2/k1 = theta2/theta5 = theta3/theta4, i.e. theta4 = theta3 theta5 / theta2. Table 1 violates it
// (theta3/theta4 = 0.205, theta2/theta5 = 0.168): no diagonal K makes K M-bar symmetric.
//
// With theta4 = theta3 theta5 / theta2 and K = diag(1, theta2/theta5) (physical units scaled by
// 1/k1), K M-bar is symmetric positive definite and
//   K (Mdot - 2 C) = [0, theta2 s2 (2 qd1 + qd2); -theta2 s2 (2 qd1 + qd2), 0]
// is skew-symmetric. For E = 1/2 qd^T K M qd along M qdd + C qd + Fv qd + f_cl(qd) = u:
//   dE/dt = qd^T K M qdd + 1/2 qd^T K Mdot qd = qd^T K (u - Fv qd - f_cl) + 1/2 qd^T K(Mdot - 2C)
//   qd
//         = qd^T K (u - Fv qd - f_cl(qd)).
// With u = 0 every term is <= 0: Fv > 0 and f_cl,i = theta tanh(50 qd_i) has the sign of qd_i.
// So E never increases. RK4's energy error per 1 ms sample is ~ (h w)^5 E with h = 0.1 ms and
// w < 100 1/s, below 1e-12 E; the per-sample check allows that much.
ThetaVector consistent_theta() {
  ThetaVector t = kPaperTheta;
  t[3] = t[2] * t[4] / t[1];
  return t;
}

double energy(const SimPlant& plant, double k2) {
  const Eigen::Matrix2d km = Vector2d(1.0, k2).asDiagonal() * plant.dynamics().inertia(plant.q());
  const Eigen::Matrix2d sym = 0.5 * (km + km.transpose());
  return 0.5 * plant.qdot().dot(sym * plant.qdot());
}

struct EnergyRun {
  double e0 = 0.0;
  double e_end = 0.0;
  int increases = 0;
  double worst_increase = 0.0;  // largest single-sample increase / e0
};

EnergyRun run_unforced(const ThetaVector& theta, const Vector2d& q0, const Vector2d& qd0,
                       int samples) {
  SimPlantParams p;
  p.theta = theta;
  p.q0_rad = q0;
  p.qdot0_rad_s = qd0;
  p.counts_per_rev = 0;
  SimPlant plant(p);
  const double k2 = theta[1] / theta[4];
  EnergyRun r;
  r.e0 = energy(plant, k2);
  double prev = r.e0;
  for (int k = 0; k < samples; ++k) {
    plant.step(Vector2d::Zero());
    const double e = energy(plant, k2);
    if (e > prev * (1.0 + 1e-12)) {
      ++r.increases;
      r.worst_increase = std::max(r.worst_increase, (e - prev) / r.e0);
    }
    prev = e;
  }
  r.e_end = prev;
  return r;
}

TEST(SimPlantEnergy, ConsistentParametersArePassive) {
  const ThetaVector t = consistent_theta();
  const Dynamics dyn(t);
  const Eigen::Matrix2d kk = Vector2d(1.0, t[1] / t[4]).asDiagonal();
  // Preconditions of the derivation, numerically: K M symmetric, K (Mdot - 2 C) skew.
  for (double q2 : {0.3, 1.2, 2.9}) {
    const Vector2d q(0.2, q2), qd(1.7, -2.3);
    const Eigen::Matrix2d km = kk * dyn.inertia(q);
    EXPECT_NEAR(km(0, 1), km(1, 0), 1e-17);
    EXPECT_GT(km.determinant(), 0.0);
    const double s = 1e-6;
    const Eigen::Matrix2d mdot = (dyn.inertia(q + s * qd) - dyn.inertia(q - s * qd)) / (2 * s);
    const Eigen::Matrix2d n = kk * (mdot - 2.0 * dyn.coriolis(q, qd));
    EXPECT_LE((n + n.transpose()).cwiseAbs().maxCoeff(), 1e-11);
  }
  for (double q2 : {0.3, M_PI / 2.0, 2.9}) {
    for (const Vector2d& qd0 : {Vector2d(3.0, -4.0), Vector2d(-10.0, 25.0), Vector2d(30.0, 30.0),
                                Vector2d(-0.05, 0.02)}) {
      const EnergyRun r = run_unforced(t, Vector2d(0.5, q2), qd0, 4000);
      EXPECT_EQ(r.increases, 0) << "q2 = " << q2 << ", qd0 = " << qd0.transpose()
                                << ", worst increase " << r.worst_increase << " E0";
      EXPECT_LT(r.e_end, r.e0);
    }
  }
  // Slow initial speeds come to rest within the 4 s.
  const EnergyRun slow = run_unforced(t, Vector2d(0.5, 1.0), Vector2d(3.0, -4.0), 4000);
  EXPECT_LT(slow.e_end, 1e-12 * slow.e0);
}

TEST(SimPlantEnergy, TableOneDecaysOverallButIsNotPassiveSampleBySample) {
  // Table 1 itself: the same quadratic form (symmetrised, K = diag(1, theta2/theta5)) still
  // decays to rest from the speeds of the task, but at high speed it can grow for a sample: the
  // skew part of K M-bar, 1/2 (theta3 - theta4 theta2/theta5) = 3e-4, couples qd1 qdd2 - qd2 qdd1,
  // a cubic term that beats the viscous loss. Found: the largest growth in one sample is about
  // 5e-4 E0 (q2 = 2.9, qd0 = (-30, -30) rad/s); none from (3, -4) rad/s.
  const ThetaVector& t = kPaperTheta;
  ASSERT_GT(std::abs(t[2] / t[3] - t[1] / t[4]), 0.03);  // no K makes K M-bar symmetric

  const EnergyRun slow = run_unforced(t, Vector2d(0.5, 1.0), Vector2d(3.0, -4.0), 4000);
  EXPECT_EQ(slow.increases, 0);
  EXPECT_LT(slow.e_end, 1e-12 * slow.e0);

  int runs_with_increase = 0;
  double worst = 0.0;
  for (double q2 : {0.3, 1.57, 2.3, 2.9}) {
    for (const Vector2d& qd0 : {Vector2d(-30.0, -30.0), Vector2d(30.0, -30.0), Vector2d(30.0, 30.0),
                                Vector2d(-15.0, 15.0)}) {
      const EnergyRun r = run_unforced(t, Vector2d(0.5, q2), qd0, 4000);
      EXPECT_LT(r.e_end, 0.6 * r.e0) << "q2 = " << q2 << ", qd0 = " << qd0.transpose();
      if (r.increases > 0) ++runs_with_increase;
      worst = std::max(worst, r.worst_increase);
    }
  }
  EXPECT_GT(runs_with_increase, 0) << "Table 1 behaved passively: has M-bar been changed?";
  EXPECT_LT(worst, 1e-2);  // never more than a small fraction of E0 in one sample
  RecordProperty("table1_runs_with_increase", runs_with_increase);
  RecordProperty("table1_worst_increase_over_E0", std::to_string(worst));
}

// --- RK4 ---------------------------------------------------------------------------------------

TEST(SimPlantIntegration, RungeKuttaIsFourthOrder) {
  // Smooth conditions (velocities stay away from the Coulomb kink at 0): the global error against
  // a fine reference falls by 2^4 = 16 per halving of the step. A coarse 10 ms sample makes the
  // error far larger than rounding.
  const auto final_state = [](int substeps) {
    SimPlantParams p;
    p.period_s = 0.01;
    p.substeps = substeps;
    p.q0_rad = Vector2d(0.5, 1.2);
    p.qdot0_rad_s = Vector2d(6.0, 5.0);
    p.counts_per_rev = 0;
    SimPlant plant(p);
    for (int k = 0; k < 20; ++k) {
      plant.step(Vector2d(0.0, 1.0));
      EXPECT_GT(plant.qdot().cwiseAbs().minCoeff(), 2.0) << "came near the Coulomb kink";
    }
    Eigen::Matrix<double, 4, 1> s;
    s << plant.q(), plant.qdot();
    return s;
  };
  const auto ref = final_state(256);
  const double e1 = (final_state(1) - ref).norm();
  const double e2 = (final_state(2) - ref).norm();
  const double e4 = (final_state(4) - ref).norm();
  EXPECT_GT(e1, 1e-10);
  EXPECT_NEAR(e1 / e2, 16.0, 3.0);
  EXPECT_NEAR(e2 / e4, 16.0, 3.0);
}

TEST(SimPlantIntegration, ContourFiguresConvergeInSubsteps) {
  // The default N = 10 substeps: the contouring figures change by < 1 % at 2N.
  const auto base = shipped_sim_config();
  ASSERT_TRUE(base);
  ASSERT_EQ(base->plant.substeps, 10);
  for (const int counts : {0, 2000}) {
    for (const ControllerKind kind :
         {ControllerKind::kSyntheticVelocity, ControllerKind::kInverseDynamics}) {
      Config cfg = *base;
      cfg.plant.counts_per_rev = counts;
      cfg.controller.type = kind;
      const SimulationOptions opt;  // 10 s, settle 2 s
      const SimulationResult n = run_offline(cfg, opt);
      cfg.plant.substeps = 20;
      const SimulationResult n2 = run_offline(cfg, opt);
      ASSERT_EQ(n.fault, FaultCode::kNone);
      ASSERT_EQ(n2.fault, FaultCode::kNone);
      EXPECT_LT(std::abs(n.contour_pp_m - n2.contour_pp_m), 0.01 * n2.contour_pp_m)
          << to_string(kind) << ", " << counts << " counts/rev: " << n.contour_pp_m << " vs "
          << n2.contour_pp_m;
      EXPECT_LT(std::abs(n.contour_rms_m - n2.contour_rms_m), 0.01 * n2.contour_rms_m)
          << to_string(kind) << ", " << counts << " counts/rev";
    }
  }
}

// --- Encoders ----------------------------------------------------------------------------------

HalReading measure_at(SimPlant& plant, const Vector2d& q) {
  plant.set_state(q, Vector2d::Zero());
  HalReading m;
  plant.measure(m);
  return m;
}

TEST(SimPlantEncoder, CountsAreFloorOfOffsetPlusPhase) {
  SimPlantParams p;
  p.counts_per_rev = 2000;
  const double delta = 2.0 * M_PI / 2000.0;
  const Vector2d q0 = p.q0_rad;
  // Phase 0.5 is rounding: +-0.49 count -> 0, +-0.51 count -> +-1.
  {
    SimPlant plant(p);
    HalReading m = measure_at(plant, q0 + Vector2d(0.49, -0.49) * delta);
    EXPECT_EQ(m.counts[0], 0);
    EXPECT_EQ(m.counts[1], 0);
    EXPECT_EQ(m.q, q0);
    m = measure_at(plant, q0 + Vector2d(0.51, -0.51) * delta);
    EXPECT_EQ(m.counts[0], 1);
    EXPECT_EQ(m.counts[1], -1);
    EXPECT_NEAR(m.q(0), q0(0) + delta, 1e-15);
    EXPECT_NEAR(m.q(1), q0(1) - delta, 1e-15);
    m = measure_at(plant, q0 + Vector2d(1234.3, -777.7) * delta);
    EXPECT_EQ(m.counts[0], 1234);
    EXPECT_EQ(m.counts[1], -778);
  }
  // Phase 0 is truncation toward -inf; per-joint phases.
  p.encoder_phase = Vector2d(0.0, 0.9);
  {
    SimPlant plant(p);
    HalReading m = measure_at(plant, q0 + Vector2d(0.99, 0.05) * delta);
    EXPECT_EQ(m.counts[0], 0);
    EXPECT_EQ(m.counts[1], 0);
    m = measure_at(plant, q0 + Vector2d(-0.01, 0.11) * delta);
    EXPECT_EQ(m.counts[0], -1);
    EXPECT_EQ(m.counts[1], 1);
  }
}

TEST(SimPlantEncoder, ErrorBoundsAndBiasFollowThePhase) {
  // counts = floor(x + phi), x = (q - q0)/delta  =>  q_meas - q = (counts - x) delta lies in
  // ((phi - 1) delta, phi delta], with mean (phi - 1/2) delta over uniformly spread x.
  for (const int cpr : {2000, 8000}) {
    for (const double phi : {0.0, 0.25, 0.5, 0.9}) {
      SimPlantParams p;
      p.counts_per_rev = cpr;
      p.encoder_phase = Vector2d(phi, phi);
      SimPlant plant(p);
      const double delta = 2.0 * M_PI / cpr;
      double sum = 0.0;
      constexpr int kN = 4000;
      for (int k = 0; k < kN; ++k) {
        // Irrational stride: x mod 1 equidistributed, never on an edge.
        const double x = -500.0 + 1000.0 * std::fmod(k * 0.6180339887498949, 1.0);
        const Vector2d q = p.q0_rad + Vector2d(x, -x) * delta;
        const HalReading m = measure_at(plant, q);
        for (int i = 0; i < 2; ++i) {
          const double e = (m.q(i) - q(i)) / delta;
          ASSERT_GT(e, phi - 1.0 - 1e-9);
          ASSERT_LE(e, phi + 1e-9);
          sum += e;
        }
      }
      EXPECT_NEAR(sum / (2 * kN), phi - 0.5, 0.01) << cpr << " counts/rev, phase " << phi;
    }
  }
}

TEST(SimPlantEncoder, ZeroCountsPerRevGivesExactPositions) {
  SimPlantParams p;
  p.counts_per_rev = 0;
  SimPlant plant(p);
  const Vector2d q(0.123456789012345, 2.98765432109876);
  const HalReading m = measure_at(plant, q);
  EXPECT_EQ(m.q, q);  // bitwise
  EXPECT_TRUE(m.has_exact_qdot);
}

TEST(SimPlantEncoder, ExactVelocityIsReported) {
  SimPlantParams p;
  p.qdot0_rad_s = Vector2d(0.7, -0.2);
  SimPlant plant(p);
  plant.step(Vector2d(0.3, 0.1));
  HalReading m;
  plant.measure(m);
  EXPECT_TRUE(m.has_exact_qdot);
  EXPECT_EQ(m.exact_qdot, plant.qdot());
}

// --- D/A ---------------------------------------------------------------------------------------

TEST(SimPlantDac, SaturatesAtTenVolts) {
  SimPlantParams p;
  p.counts_per_rev = 0;
  SimPlant a(p), b(p), c(p);
  a.step(Vector2d(25.0, -13.0));
  EXPECT_EQ(a.applied_u(), Vector2d(10.0, -10.0));
  b.step(Vector2d(10.0, -10.0));
  EXPECT_EQ(a.q(), b.q());  // the plant saw exactly +-10 V
  EXPECT_EQ(a.qdot(), b.qdot());
  c.step(Vector2d(9.99, -3.0));
  EXPECT_EQ(c.applied_u(), Vector2d(9.99, -3.0));
  // A D/A cannot output NaN: non-finite commands become 0 V.
  SimPlant d(p);
  d.step(Vector2d(NAN, 1.0));
  EXPECT_TRUE(d.applied_u().allFinite());
  EXPECT_TRUE(d.q().allFinite());
}

TEST(SimPlantDac, SimHalHoldsTheWrittenVoltageAcrossTicks) {
  // The loop's order: on_tick(k) integrates the plant to k T with the latched u, read() samples,
  // write() latches the next u (the D/A holds it until the next write).
  SimPlantParams p;
  p.counts_per_rev = 0;
  SimHal hal(p);
  SimPlant ref(p);
  hal.on_tick(0);  // the first tick only sets the clock
  HalReading m;
  ASSERT_EQ(hal.read(m), HalStatus::kOk);
  EXPECT_EQ(m.q, p.q0_rad);
  for (std::uint64_t k = 1; k <= 5; ++k) {
    ASSERT_EQ(hal.write(Vector2d(2.0, -1.0)), HalStatus::kOk);
    hal.on_tick(k);
    ref.step(Vector2d(2.0, -1.0));
  }
  ASSERT_EQ(hal.read(m), HalStatus::kOk);
  EXPECT_EQ(m.q, ref.q());
  // Skipped periods: the arm moves on under the held voltage.
  hal.on_tick(8);
  for (int i = 0; i < 3; ++i) ref.step(Vector2d(2.0, -1.0));
  EXPECT_EQ(hal.plant().q(), ref.q());
  EXPECT_EQ(hal.plant().qdot(), ref.qdot());
  // Saturation at the D/A.
  ASSERT_EQ(hal.write(Vector2d(40.0, 0.0)), HalStatus::kOk);
  hal.on_tick(9);
  EXPECT_EQ(hal.plant().applied_u(), Vector2d(10.0, 0.0));
  ASSERT_EQ(hal.write_zero(), HalStatus::kOk);
  hal.on_tick(10);
  EXPECT_EQ(hal.plant().applied_u(), Vector2d::Zero());
  EXPECT_EQ(hal.reference_posture(), p.q0_rad);
}

// --- Noise -------------------------------------------------------------------------------------

std::vector<Vector2d> noisy_readings(std::uint64_t seed, int n) {
  SimPlantParams p;
  p.counts_per_rev = 0;
  p.noise_std_rad = 1e-3;
  p.noise_seed = seed;
  SimPlant plant(p);
  std::vector<Vector2d> out;
  for (int k = 0; k < n; ++k) {
    HalReading m;
    plant.measure(m);
    out.push_back(m.q);
    plant.step(Vector2d(0.5, -0.5));
  }
  return out;
}

TEST(SimPlantNoise, FixedSeedIsDeterministic) {
  const auto a = noisy_readings(7, 2000);
  const auto b = noisy_readings(7, 2000);
  const auto c = noisy_readings(8, 2000);
  ASSERT_EQ(a.size(), b.size());
  int differ = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k], b[k]) << "k = " << k;  // bitwise
    if (a[k] != c[k]) ++differ;
  }
  EXPECT_EQ(differ, static_cast<int>(a.size()));

  // And it is noise of the configured size: subtract the noiseless trajectory.
  SimPlantParams p;
  p.counts_per_rev = 0;
  SimPlant clean(p);
  double sum = 0.0, sum_sq = 0.0;
  for (const Vector2d& q : a) {
    HalReading m;
    clean.measure(m);
    for (int i = 0; i < 2; ++i) {
      const double e = q(i) - m.q(i);
      sum += e;
      sum_sq += e * e;
    }
    clean.step(Vector2d(0.5, -0.5));
  }
  const double n = 2.0 * static_cast<double>(a.size());
  const double mean = sum / n, sd = std::sqrt(sum_sq / n - mean * mean);
  EXPECT_NEAR(sd, 1e-3, 0.05e-3);  // sd of the sd estimate: 1e-3 / sqrt(2 n) = 1.1e-5
  EXPECT_NEAR(mean, 0.0, 0.1e-3);  // sd of the mean: 1e-3 / sqrt(n) = 1.6e-5
}

TEST(SimPlantNoise, NoNoiseByDefault) {
  SimPlantParams p;
  p.counts_per_rev = 0;
  SimPlant plant(p);
  HalReading a, b;
  plant.measure(a);
  plant.measure(b);
  EXPECT_EQ(a.q, b.q);
  EXPECT_EQ(a.q, p.q0_rad);
}

}  // namespace
}  // namespace armctl
