// The file and joint_fourier kinds, the duration rules, the sampled path, the contouring error of
// the sampled path, and that the loop's calls allocate nothing (model/trajectory.h). The other
// kinds are in test_trajectory_kinds.cpp. Tolerances are derived beside them.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "model/kinematics.h"
#include "model/trajectory.h"
#include "support/alloc_counter.h"
#include "support/trajectory_checks.h"

namespace armctl {
namespace {

using test::kEps;
using test::kTrajRig;
using test::traj_check_derivatives;
using test::traj_config;
using test::traj_max_abs;
using test::traj_times;
using test::traj_times_inside;
using test::TrajFdBounds;

constexpr double kPathsInf = std::numeric_limits<double>::infinity();

// The paper's circle sampled every h from t0 (t0 != 0: the file's time is shifted to start at 0).
constexpr double kPathsT0 = 5.0;  // [s]
TrajectoryConfig paths_sampled_circle(double h, double length_s, bool derivatives) {
  const CircleTrajectory circle{CircleParams{}};
  TrajectoryConfig c = traj_config(TrajectoryKind::kFile);
  const int n = static_cast<int>(std::lround(length_s / h)) + 1;
  for (int i = 0; i < n; ++i) {
    TrajectorySample s;
    s.t_s = kPathsT0 + i * h;
    const CartesianReference r = circle.at(s.t_s);
    s.y = r.y;
    if (derivatives) {
      s.ydot = r.ydot;
      s.yddot = r.yddot;
    }
    c.file.samples.push_back(s);
  }
  return c;
}

// Worst component errors of y, ydot, yddot against the circle over [0, length), every 0.1 ms
// (from the end on the file holds its last point at rest, the circle goes on).
struct PathsErrors {
  double y = 0.0, ydot = 0.0, yddot = 0.0;
};
PathsErrors paths_circle_errors(const Trajectory& tr, double length_s) {
  const CircleTrajectory circle{CircleParams{}};
  PathsErrors e;
  for (int k = 0; k < static_cast<int>(std::lround(length_s / 1e-4)); ++k) {
    const double t = 1e-4 * k;
    const CartesianReference a = tr.at(t), b = circle.at(kPathsT0 + t);
    e.y = std::max(e.y, traj_max_abs(a.y - b.y));
    e.ydot = std::max(e.ydot, traj_max_abs(a.ydot - b.ydot));
    e.yddot = std::max(e.yddot, traj_max_abs(a.yddot - b.yddot));
  }
  return e;
}

// max over v in [0, 1] of |f(v)| on a fine grid (for the smooth, low-degree f below the grid's
// error is far below the margins the bounds carry).
template <typename F>
double paths_max_on_unit(F f) {
  double m = 0.0;
  for (int k = 0; k <= 100000; ++k) m = std::max(m, std::fabs(f(k / 100000.0)));
  return m;
}

// --- file, with derivatives: quintic Hermite ----------------------------------------------------
//
// Hermite interpolation error on [0, h] with y, y', y'' matched at both ends (6 conditions):
//   e(u) = f[X, u] w(u),  w(u) = u^3 (u - h)^3,  |f[X, u]| <= M6 / 6!,
// so |e| <= M6/720 h^6/64. Differentiating (d/du f[X, u] = f[X, u, u], |.| <= M7/7!):
//   |e'|  <= M6/720 max|w'| + M7/5040 max|w|,
//   |e''| <= M6/720 max|w''| + 2 M7/5040 max|w'| + 2 M8/40320 max|w|,
// with max|w| = h^6/64, max|w'| = h^5 max|3 v^2 (v-1)^2 (2v-1)|, max|w''| = h^4 max|6 v (v-1)
// (5v^2 - 5v + 1)|. For the circle Mn = r0 w^n per component. Rounding adds far less than the
// margins added below (each term's magnitude times a few eps: y ~ 0.2 m, the cancelling
// polynomial terms of ydot ~ 10 m/s and of yddot ~ 4e3 m/s^2 at h = 10 ms).
TEST(TrajectoryFile, WithDerivativesReproducesASampledCircle) {
  const double h = 0.01, length = 2.0;
  const Trajectory tr(paths_sampled_circle(h, length, true), kTrajRig);
  const CircleParams p;
  const double w = p.speed_mps / p.radius_m;
  const auto M = [&](int n) { return p.radius_m * std::pow(w, n); };
  const double w0 = std::pow(h, 6) / 64;
  const double w1 = std::pow(h, 5) * paths_max_on_unit([](double v) {
                      return 3 * v * v * (v - 1) * (v - 1) * (2 * v - 1);
                    });
  const double w2 = std::pow(h, 4) * paths_max_on_unit([](double v) {
                      return 6 * v * (v - 1) * (5 * v * v - 5 * v + 1);
                    });
  const double bound_y = M(6) / 720 * w0 + 1e-15;
  const double bound_v = M(6) / 720 * w1 + M(7) / 5040 * w0 + 1e-13;
  const double bound_a = M(6) / 720 * w2 + 2 * M(7) / 5040 * w1 + 2 * M(8) / 40320 * w0 + 1e-10;
  const PathsErrors e = paths_circle_errors(tr, length);
  EXPECT_LE(e.y, bound_y);
  EXPECT_LT(e.y, 1e-6);  // the requirement; the bound is 5e-14 m
  EXPECT_LE(e.ydot, bound_v);
  EXPECT_LE(e.yddot, bound_a);
  EXPECT_NEAR(tr.duration_s(), length, 1e-12);
}

// --- file, without derivatives: the not-a-knot spline --------------------------------------------
//
// The not-a-knot spline reproduces any cubic (one cubic across the first two and the last two
// intervals, so a cubic meets every condition). A natural spline (yddot = 0 at the ends) or a
// clamped one would not. Left to rounding: eps |y| / h^k amplified by the spline's diagonally
// dominant system (a few times): y < 1e-15 m, ydot < 1e-12 m/s, yddot < 1e-9 m/s^2 at h = 10 ms.
TEST(TrajectoryFile, WithoutDerivativesReproducesACubicExactly) {
  TrajectoryConfig c = traj_config(TrajectoryKind::kFile);
  const auto cubic = [](double t) {
    return Vec2(0.10 + 0.02 * t - 0.01 * t * t + 0.003 * t * t * t,
                0.12 - 0.01 * t + 0.015 * t * t - 0.004 * t * t * t);
  };
  const auto cubic_dot = [](double t) {
    return Vec2(0.02 - 0.02 * t + 0.009 * t * t, -0.01 + 0.03 * t - 0.012 * t * t);
  };
  const auto cubic_ddot = [](double t) { return Vec2(-0.02 + 0.018 * t, 0.03 - 0.024 * t); };
  for (int i = 0; i <= 200; ++i) {
    TrajectorySample s;
    s.t_s = 0.01 * i;
    s.y = cubic(s.t_s);
    c.file.samples.push_back(s);
  }
  const Trajectory tr(c, kTrajRig);
  for (const double t : traj_times(0.0, 2.0, 401, 1e-9)) {
    const CartesianReference r = tr.at(t);
    ASSERT_LE(traj_max_abs(r.y - cubic(t)), 1e-15) << t;
    ASSERT_LE(traj_max_abs(r.ydot - cubic_dot(t)), 1e-12) << t;
    ASSERT_LE(traj_max_abs(r.yddot - cubic_ddot(t)), 1e-9) << t;
  }
}

// Error of the not-a-knot spline for a smooth f on uniform knots, to leading order in h (f''''
// locally constant). The periodic part: M_i = f''_i - h^2 f''''/12 (solves the interior rows
// exactly for a quartic), e = f'''' u^2 (h - u)^2 / 24. The end condition M0 - 2 M1 + M2 = 0
// adds delta_j = A lambda^j h^2 f'''' to M_j, lambda = sqrt(3) - 2 (the interior rows'
// homogeneous solution), A = -1/(1 - lambda)^2 (from f''_0 - 2 f''_1 + f''_2 = h^2 f''''); the
// correction z on interval j has z'' = -(delta_j (1 - v) + delta_j+1 v), z = 0 at both knots.
// Returned: max |e|, |e'|, |e''| over the intervals from an end, in h^4 f'''', h^3 f'''',
// h^2 f''''.
std::array<double, 3> paths_not_a_knot_constants() {
  const double lambda = std::sqrt(3.0) - 2.0, A = -1.0 / ((1.0 - lambda) * (1.0 - lambda));
  std::array<double, 3> c{};
  for (int j = 0; j < 12; ++j) {
    const double d0 = A * std::pow(lambda, j), d1 = A * std::pow(lambda, j + 1);
    const double k = d0 / 3 + d1 / 6;  // z's linear term: z(1) = 0
    c[0] = std::max(c[0], paths_max_on_unit([&](double v) {
                      return v * v * (1 - v) * (1 - v) / 24 -
                             (d0 * (v * v / 2 - v * v * v / 6) + d1 * v * v * v / 6 - k * v);
                    }));
    c[1] = std::max(c[1], paths_max_on_unit([&](double v) {
                      return v * (1 - v) * (1 - 2 * v) / 12 -
                             (d0 * (v - v * v / 2) + d1 * v * v / 2 - k);
                    }));
    c[2] = std::max(c[2], paths_max_on_unit([&](double v) {
                      return v * (v - 1) / 2 + 1.0 / 12 - (d0 * (1 - v) + d1 * v);
                    }));
  }
  return c;
}

// The circle at 10 ms: the bound is the leading-order error C_k h^(4-k) M4 (C_0 = 0.0283 at the
// ends, 2.2 times the complete spline's Hall-Meyer 5/384; the interior's 1/384) times 1.6: the
// next order adds a relative h |f^(5)| / |f^(4)| = h w = 0.06 times a constant of order one. And
// the order itself: halving h divides the error by 2^4 = 16 (a natural spline's ends: by 4).
TEST(TrajectoryFile, WithoutDerivativesMeetsTheNotAKnotErrorBound) {
  const double length = 2.0;
  const Trajectory tr10(paths_sampled_circle(0.01, length, false), kTrajRig);
  const Trajectory tr5(paths_sampled_circle(0.005, length, false), kTrajRig);
  const CircleParams p;
  const double w = p.speed_mps / p.radius_m, M4 = p.radius_m * std::pow(w, 4), h = 0.01;
  const std::array<double, 3> C = paths_not_a_knot_constants();
  EXPECT_NEAR(C[0], 0.02826, 1e-5);  // the value derived by hand, as a check of the formula
  const PathsErrors e10 = paths_circle_errors(tr10, length);
  const PathsErrors e5 = paths_circle_errors(tr5, length);
  EXPECT_LE(e10.y, 1.6 * C[0] * std::pow(h, 4) * M4);
  EXPECT_LE(e10.ydot, 1.6 * C[1] * std::pow(h, 3) * M4);
  EXPECT_LE(e10.yddot, 1.6 * C[2] * h * h * M4);
  EXPECT_GT(e10.y, 0.5 * C[0] * std::pow(h, 4) * M4);  // the ends' constant, not the interior's
  EXPECT_NEAR(e10.y / e5.y, 16.0, 2.0);
  EXPECT_NEAR(e10.yddot / e5.yddot, 4.0, 0.5);  // yddot is O(h^2)
}

TEST(TrajectoryFile, StartsAtTheFirstSampleAndHoldsTheLastAtRest) {
  for (const bool derivatives : {true, false}) {
    const TrajectoryConfig c = paths_sampled_circle(0.01, 1.0, derivatives);
    const Trajectory tr(c, kTrajRig);
    EXPECT_EQ(tr.at(0.0).y, c.file.samples.front().y);
    EXPECT_NEAR(tr.duration_s(), 1.0, 1e-12);
    EXPECT_EQ(tr.period_s(), 0.0);
    for (const double t : {tr.duration_s(), tr.duration_s() + 0.5, 1e5}) {
      EXPECT_EQ(tr.at(t).y, c.file.samples.back().y);
      EXPECT_EQ(tr.at(t).ydot, Vec2::Zero());
      EXPECT_EQ(tr.at(t).yddot, Vec2::Zero());
    }
    // Before the start: the first point, at rest.
    EXPECT_EQ(tr.at(-1.0).y, c.file.samples.front().y);
    EXPECT_EQ(tr.at(-1.0).ydot, Vec2::Zero());
  }
}

TEST(TrajectoryFile, FileRowAtNamesTheSampleAtOrBeforeT) {
  const TrajectoryConfig c = paths_sampled_circle(0.01, 0.5, false);  // 51 samples
  const Trajectory tr(c, kTrajRig);
  for (int i = 0; i < 51; ++i) {
    const double t = c.file.samples[i].t_s - kPathsT0;
    EXPECT_EQ(tr.file_row_at(t), i + 1) << i;
    EXPECT_EQ(tr.file_row_at(t + 0.005), i + 1) << i;
    if (i > 0) EXPECT_EQ(tr.file_row_at(t - 1e-9), i) << i;
  }
  EXPECT_EQ(tr.file_row_at(-1.0), 1);
  EXPECT_EQ(tr.file_row_at(100.0), 51);
  EXPECT_EQ(Trajectory(traj_config(TrajectoryKind::kCircle), kTrajRig).file_row_at(0.1), 0);
}

TEST(TrajectoryFile, RefusesNonIncreasingTimesAndTooFewSamples) {
  TrajectoryConfig c = paths_sampled_circle(0.01, 0.1, false);
  c.file.samples[4].t_s = c.file.samples[3].t_s;
  try {
    const Trajectory tr(c, kTrajRig);
    ADD_FAILURE() << "a repeated time was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "trajectory file: sample 5: the time is not after the previous sample's (times "
                 "must increase)");
  }
  c = paths_sampled_circle(0.01, 0.02, false);  // 3 samples: too few for not-a-knot
  EXPECT_THROW(Trajectory(c, kTrajRig), std::invalid_argument);
  c = paths_sampled_circle(0.01, 0.01, true);  // 2 samples with derivatives: one quintic
  EXPECT_NO_THROW(Trajectory(c, kTrajRig));
  c.file.samples.clear();
  EXPECT_THROW(Trajectory(c, kTrajRig), std::invalid_argument);
}

// Derivatives on one row missing: the spline through y for all, as if none were given.
TEST(TrajectoryFile, DerivativesOnOnlySomeRowsAreIgnored) {
  TrajectoryConfig with = paths_sampled_circle(0.01, 0.5, true);
  with.file.samples[7].yddot(1) = std::numeric_limits<double>::quiet_NaN();
  const Trajectory some(with, kTrajRig);
  const Trajectory none(paths_sampled_circle(0.01, 0.5, false), kTrajRig);
  for (const double t : traj_times(0.0, 0.5, 101, 0.0)) {
    EXPECT_EQ(some.at(t).y, none.at(t).y) << t;
    EXPECT_EQ(some.at(t).yddot, none.at(t).yddot) << t;
  }
}

// Quintic segments: y^(5) = 120 c5 ~ f^(5) = r0 w^5 = 389 m/s^5 (bounded here ten times over:
// the truncation term is then still 1e-14, under the rounding term); cubic ones: y^(5) = 0.
TEST(TrajectoryFile, DerivativesMatchCentralDifferences) {
  for (const bool derivatives : {true, false}) {
    const TrajectoryConfig c = paths_sampled_circle(0.01, 0.5, derivatives);
    const Trajectory tr(c, kTrajRig);
    std::vector<double> knots;
    for (const TrajectorySample& s : c.file.samples) knots.push_back(s.t_s - kPathsT0);
    TrajFdBounds b;
    b.y5 = derivatives ? 10 * 0.05 * std::pow(6.0, 5) : 0.0;
    const std::vector<double> times = traj_times_inside(knots);
    EXPECT_EQ(traj_check_derivatives(tr, times, 1e-4, b), static_cast<int>(times.size()));
  }
}

// --- joint_fourier -------------------------------------------------------------------------------

TrajectoryConfig paths_fourier() {
  TrajectoryConfig c = traj_config(TrajectoryKind::kJointFourier);
  c.joint_fourier.base_hz = 0.2;
  c.joint_fourier.offset_rad = Vec2(0.3, 1.4);
  c.joint_fourier.sin_rad = {std::vector<double>{0.2, 0.05}, std::vector<double>{0.1}};
  c.joint_fourier.cos_rad = {std::vector<double>{0.1}, std::vector<double>{-0.15, 0.05, 0.02}};
  return c;
}

// The test's own q(t), summed in the same order, so that h(q) is bit-identical.
Vec2 paths_fourier_q(const JointFourierParams& p, double t) {
  const double w = 2.0 * M_PI * p.base_hz;
  Vec2 q = p.offset_rad;
  for (int j = 0; j < 2; ++j) {
    for (std::size_t k = 0; k < std::max(p.sin_rad[j].size(), p.cos_rad[j].size()); ++k) {
      const double wk = static_cast<double>(k + 1) * w;
      const double a = k < p.sin_rad[j].size() ? p.sin_rad[j][k] : 0.0;
      const double b = k < p.cos_rad[j].size() ? p.cos_rad[j][k] : 0.0;
      q(j) += a * std::sin(wk * t) + b * std::cos(wk * t);
    }
  }
  return q;
}

TEST(TrajectoryJointFourier, YIsHOfQExactlyWithPeriodOneOverBaseHz) {
  TrajectoryConfig c = paths_fourier();
  const Trajectory tr(c, kTrajRig);
  const Kinematics kin(kTrajRig);
  for (const double t : traj_times(0.0, 12.0, 300, 0.0)) {
    EXPECT_EQ(tr.at(t).y, kin.forward(paths_fourier_q(c.joint_fourier, t))) << t;
  }
  EXPECT_EQ(tr.period_s(), 5.0);
  EXPECT_EQ(tr.duration_s(), kPathsInf);
  EXPECT_LE((tr.at(5.0 + 1.3).y - tr.at(1.3).y).norm(), 1e-15);
  c.laps = 2;
  EXPECT_EQ(Trajectory(c, kTrajRig).duration_s(), 10.0);
}

// y_i = sum over the links of l sin(phi) (or -l cos(phi)), phi = q1 or q1 + q2, a trigonometric
// polynomial with |phi^(m)| <= Phi_m = sum_k (|S_k| + |C_k|) (k w)^m. By Faa di Bruno,
// |d^n sin(phi(t)) / dt^n| <= B_n(Phi_1, .., Phi_n), the complete Bell polynomial (all terms
// positive). So |y^(n)| <= l1 B_n(Phi(q1)) + l2 B_n(Phi(q1 + q2)).
double paths_bell(int n, const std::array<double, 7>& x) {
  if (n == 5) {
    return std::pow(x[1], 5) + 10 * std::pow(x[1], 3) * x[2] + 15 * x[1] * x[2] * x[2] +
           10 * x[1] * x[1] * x[3] + 10 * x[2] * x[3] + 5 * x[1] * x[4] + x[5];
  }
  return std::pow(x[1], 6) + 15 * std::pow(x[1], 4) * x[2] + 20 * std::pow(x[1], 3) * x[3] +
         45 * x[1] * x[1] * x[2] * x[2] + 15 * x[1] * x[1] * x[4] + 15 * std::pow(x[2], 3) +
         60 * x[1] * x[2] * x[3] + 6 * x[1] * x[5] + 10 * x[3] * x[3] + 15 * x[2] * x[4] + x[6];
}

TEST(TrajectoryJointFourier, DerivativesMatchCentralDifferences) {
  const TrajectoryConfig c = paths_fourier();
  const JointFourierParams& p = c.joint_fourier;
  const Trajectory tr(c, kTrajRig);
  const double w = 2.0 * M_PI * p.base_hz;
  // Phi_m of q1 and of q1 + q2 (the second's amplitudes at most the sums of both joints').
  std::array<double, 7> phi1{}, phi12{};
  for (int m = 1; m <= 6; ++m) {
    for (int j = 0; j < 2; ++j) {
      for (const std::vector<double>* coefficients : {&p.sin_rad[j], &p.cos_rad[j]}) {
        for (std::size_t k = 0; k < coefficients->size(); ++k) {
          const double term =
              std::fabs((*coefficients)[k]) * std::pow(static_cast<double>(k + 1) * w, m);
          if (j == 0) phi1[m] += term;
          phi12[m] += term;
        }
      }
    }
  }
  const double l1 = kTrajRig.l1_m, l2 = kTrajRig.l2_m;
  TrajFdBounds b;
  b.y5 = l1 * paths_bell(5, phi1) + l2 * paths_bell(5, phi12);
  b.y6 = l1 * paths_bell(6, phi1) + l2 * paths_bell(6, phi12);
  b.v = l1 * phi1[1] + l2 * phi12[1];
  b.a = l1 * (phi1[2] + phi1[1] * phi1[1]) + l2 * (phi12[2] + phi12[1] * phi12[1]);
  b.rounding = 64.0;  // q's sum, then h's trigonometry on it
  EXPECT_EQ(traj_check_derivatives(tr, traj_times(0.0, 15.0, 200, 0.0), 1e-3, b), 200);
}

// --- duration and path ---------------------------------------------------------------------------

TEST(TrajectoryDuration, PeriodicKindsTakeLapsOrDurationOrTheSmallerOfBoth) {
  TrajectoryConfig c = traj_config(TrajectoryKind::kLemniscate);  // P = 4 s
  EXPECT_EQ(Trajectory(c, kTrajRig).duration_s(), kPathsInf);
  c.laps = 3;
  EXPECT_EQ(Trajectory(c, kTrajRig).duration_s(), 12.0);
  c.duration_s = 7.5;
  EXPECT_EQ(Trajectory(c, kTrajRig).duration_s(), 7.5);
  c.laps = 1;
  EXPECT_EQ(Trajectory(c, kTrajRig).duration_s(), 4.0);
  c.laps = 0;
  EXPECT_EQ(Trajectory(c, kTrajRig).duration_s(), 7.5);
  c.kind = TrajectoryKind::kCircle;
  c.duration_s = 0.0;
  c.laps = 2;
  EXPECT_EQ(Trajectory(c, kTrajRig).duration_s(), 2 * (2.0 * M_PI * 0.05 / 0.30));
}

TEST(TrajectoryDuration, FiniteKindsTakeTheirLengthOrAShorterDuration) {
  TrajectoryConfig c = traj_config(TrajectoryKind::kWaypoints);
  c.waypoints.points_m = {Vec2(0.10, 0.10), Vec2(0.15, 0.10)};  // 0.9375 s (speed-bound)
  const double own = 15.0 / 8.0 * 0.05 / 0.10;
  EXPECT_NEAR(Trajectory(c, kTrajRig).duration_s(), own, 1e-15);
  EXPECT_EQ(Trajectory(c, kTrajRig).period_s(), 0.0);
  c.laps = 5;  // not for a finite kind
  EXPECT_NEAR(Trajectory(c, kTrajRig).duration_s(), own, 1e-15);
  c.duration_s = 0.5;
  EXPECT_EQ(Trajectory(c, kTrajRig).duration_s(), 0.5);
  c.duration_s = 10.0;
  EXPECT_NEAR(Trajectory(c, kTrajRig).duration_s(), own, 1e-15);
}

TEST(TrajectoryPath, PeriodicIsOneClosedPeriodOf2048Points) {
  const Trajectory tr(traj_config(TrajectoryKind::kLemniscate), kTrajRig);
  ASSERT_EQ(tr.path().size(), 2048u);
  for (std::size_t i = 0; i < 2048; i += 97) {
    EXPECT_EQ(tr.path()[i], tr.at(tr.period_s() * i / 2048).y) << i;
  }
  EXPECT_GT((tr.path().back() - tr.path().front()).norm(), 1e-5);  // the first is not repeated
}

TEST(TrajectoryPath, FiniteIsSampledEvery5msUpTo4096PointsWithBothEnds) {
  TrajectoryConfig c = traj_config(TrajectoryKind::kWaypoints);
  c.waypoints.points_m = {Vec2(0.10, 0.10), Vec2(0.15, 0.10)};  // 0.9375 s
  const Trajectory short_path(c, kTrajRig);
  ASSERT_EQ(short_path.path().size(), 189u);  // ceil(0.9375 / 0.005) + 1
  EXPECT_EQ(short_path.path().front(), c.waypoints.points_m.front());
  EXPECT_EQ(short_path.path().back(), c.waypoints.points_m.back());
  EXPECT_EQ(short_path.path()[100], short_path.at(short_path.duration_s() * 100 / 188).y);
  const TrajectoryConfig f = paths_sampled_circle(0.01, 100.0, false);  // 100 s: capped
  const Trajectory long_path(f, kTrajRig);
  ASSERT_EQ(long_path.path().size(), 4096u);
  EXPECT_EQ(long_path.path().back(), f.file.samples.back().y);
}

// --- contouring error ----------------------------------------------------------------------------

TEST(TrajectoryContouring, ZeroOnThePathsSamples) {
  std::vector<TrajectoryConfig> configs = {traj_config(TrajectoryKind::kLemniscate),
                                           paths_sampled_circle(0.01, 1.0, false), paths_fourier()};
  TrajectoryConfig w = traj_config(TrajectoryKind::kWaypoints);
  w.waypoints.points_m = {Vec2(0.10, 0.10), Vec2(0.15, 0.12), Vec2(0.12, 0.16)};
  configs.push_back(w);
  w.waypoints.mode = WaypointMode::kSpline;
  configs.push_back(w);
  for (const TrajectoryConfig& c : configs) {
    const Trajectory tr(c, kTrajRig);
    for (const Vec2& p : tr.path()) ASSERT_LE(tr.contouring_error(p), 1e-17) << to_string(c.kind);
  }
}

TEST(TrajectoryContouring, ExactDistanceFromAStraightSegment) {
  TrajectoryConfig c = traj_config(TrajectoryKind::kWaypoints);
  c.waypoints.points_m = {Vec2(0.10, 0.10), Vec2(0.20, 0.10)};  // every path point at y = 0.10
  const Trajectory tr(c, kTrajRig);
  EXPECT_DOUBLE_EQ(tr.contouring_error(Vec2(0.15, 0.13)), 0.13 - 0.10);  // beside it
  EXPECT_DOUBLE_EQ(tr.contouring_error(Vec2(0.17, 0.08)), 0.10 - 0.08);  // the other side
  EXPECT_DOUBLE_EQ(tr.contouring_error(Vec2(0.25, 0.14)), std::hypot(0.05, 0.04));  // past it
  EXPECT_DOUBLE_EQ(tr.contouring_error(Vec2(0.07, 0.06)), std::hypot(0.03, 0.04));  // before
  EXPECT_LE(tr.contouring_error(Vec2(0.1234, 0.10)), 1e-17);  // on it (rounding of the foot)
}

// The blocks' pruning skips only blocks that cannot hold the closest point: the same as looking
// at every segment, for points near and far, inside and outside the path.
TEST(TrajectoryContouring, EqualsTheDistanceToEverySegment) {
  const auto brute = [](const std::vector<Vec2>& pts, bool closed, const Vec2& y) {
    double best = kPathsInf;
    const std::size_t n = pts.size(), segments = closed ? n : n - 1;
    for (std::size_t i = 0; i < segments; ++i) {
      const Vec2& a = pts[i];
      const Vec2 d = pts[(i + 1) % n] - a;
      const double s = std::clamp((y - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
      best = std::min(best, (y - a - s * d).norm());
    }
    return best;
  };
  const std::vector<std::pair<TrajectoryConfig, bool>> cases = {
      {traj_config(TrajectoryKind::kLemniscate), true},
      {paths_fourier(), true},
      {paths_sampled_circle(0.01, 30.0, false), false}};
  for (const auto& [c, closed] : cases) {
    const Trajectory tr(c, kTrajRig);
    int checked = 0;
    for (int i = 0; i < 40; ++i) {
      for (int j = 0; j < 40; ++j) {
        const Vec2 y(-0.05 + 0.3 * i / 39, -0.05 + 0.3 * j / 39);
        ASSERT_NEAR(tr.contouring_error(y), brute(tr.path(), closed, y), 1e-16)
            << to_string(c.kind) << " at " << y.transpose();
        ++checked;
      }
    }
    EXPECT_EQ(checked, 1600);
  }
}

// --- the loop's calls -------------------------------------------------------------------------

TEST(TrajectoryRealTime, AtContouringErrorAndFileRowDoNotAllocate) {
  ARMCTL_SKIP_IF_ALLOCATIONS_UNCOUNTED();
  TrajectoryConfig w = traj_config(TrajectoryKind::kWaypoints);
  w.waypoints.points_m = {Vec2(0.10, 0.10), Vec2(0.15, 0.12), Vec2(0.12, 0.16)};
  std::vector<Trajectory> all;
  all.emplace_back(traj_config(TrajectoryKind::kCircle), kTrajRig);
  all.emplace_back(traj_config(TrajectoryKind::kLemniscate), kTrajRig);
  all.emplace_back(w, kTrajRig);
  all.emplace_back(paths_sampled_circle(0.01, 1.0, true), kTrajRig);
  all.emplace_back(paths_fourier(), kTrajRig);
  double sink = 0.0;
  const std::size_t before = test::allocations_on_this_thread();
  for (const Trajectory& tr : all) {
    for (int k = 0; k < 2000; ++k) {
      const CartesianReference r = tr.at(1e-3 * k);
      sink += r.y.x() + tr.contouring_error(r.y + Vec2(1e-3, 0.0)) + tr.file_row_at(1e-3 * k);
    }
  }
  EXPECT_EQ(test::allocations_on_this_thread() - before, 0u);
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
}  // namespace armctl
