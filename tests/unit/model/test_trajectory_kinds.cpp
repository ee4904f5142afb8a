// The trajectory kinds behind Trajectory (model/trajectory.h): the circle, the lemniscate and the
// waypoints (minimum jerk, spline). The file kind, joint_fourier, durations and contouring errors
// are in test_trajectory_paths.cpp; the CSV reader and the smoothness check in
// test_trajectory_csv.cpp. Tolerances are derived in the comments beside them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "model/kinematics.h"
#include "model/trajectory.h"
#include "support/trajectory_checks.h"

namespace armctl {
namespace {

using test::kTrajRig;
using test::traj_check_derivatives;
using test::traj_config;
using test::traj_times;
using test::traj_times_inside;
using test::TrajFdBounds;

// --- circle --------------------------------------------------------------------------------------

TEST(TrajectoryCircle, BitIdenticalToCircleTrajectory) {
  TrajectoryConfig c = traj_config(TrajectoryKind::kCircle);
  c.centre_m = Vec2(0.11, 0.09);
  c.radius_m = 0.04;
  c.speed_mps = 0.25;
  const Trajectory tr(c, kTrajRig);
  const CircleTrajectory circle(c.circle());
  for (int i = -100; i < 5000; ++i) {
    const double t = 0.00137 * i;
    const CartesianReference a = tr.at(t), b = circle.at(t);
    for (int k = 0; k < 2; ++k) {
      ASSERT_EQ(a.y(k), b.y(k)) << t;
      ASSERT_EQ(a.ydot(k), b.ydot(k)) << t;
      ASSERT_EQ(a.yddot(k), b.yddot(k)) << t;
    }
  }
  EXPECT_EQ(tr.period_s(), 2.0 * M_PI * 0.04 / 0.25);
  EXPECT_EQ(tr.duration_s(), std::numeric_limits<double>::infinity());
  EXPECT_EQ(tr.kind(), TrajectoryKind::kCircle);
  EXPECT_EQ(tr.file_row_at(1.0), 0);
  EXPECT_EQ(tr.path().size(), 2048u);
}

// e_C = r0 - |y - y_c|: positive inside, negative outside, exactly CircleTrajectory's.
TEST(TrajectoryCircle, ContouringErrorIsThePapersSignedFormula) {
  const TrajectoryConfig c = traj_config(TrajectoryKind::kCircle);
  const Trajectory tr(c, kTrajRig);
  const CircleTrajectory circle(c.circle());
  const Vec2 inside = c.centre_m + Vec2(0.01, 0.0), outside = c.centre_m + Vec2(0.0, -0.07);
  EXPECT_EQ(tr.contouring_error(inside), circle.contouring_error(inside));
  EXPECT_NEAR(tr.contouring_error(inside), 0.04, 1e-15);
  EXPECT_NEAR(tr.contouring_error(outside), -0.02, 1e-15);
  for (const double t : traj_times(0.0, 3.0, 50, 0.0)) {
    const Vec2 y = tr.at(t).y + Vec2(0.003, -0.002);
    EXPECT_EQ(tr.contouring_error(y), c.radius_m - (y - c.centre_m).norm());
  }
}

// The circle's derivatives are r0 w^n, w = v0 / r0 = 6 rad/s: y5 = r0 w^5, y6 = r0 w^6.
TEST(TrajectoryCircle, DerivativesMatchCentralDifferences) {
  const TrajectoryConfig c = traj_config(TrajectoryKind::kCircle);
  const Trajectory tr(c, kTrajRig);
  const double w = c.speed_mps / c.radius_m;
  TrajFdBounds b;
  b.y5 = c.radius_m * std::pow(w, 5);
  b.y6 = c.radius_m * std::pow(w, 6);
  b.v = c.speed_mps;
  b.a = c.radius_m * w * w;
  EXPECT_EQ(traj_check_derivatives(tr, traj_times(0.0, 3.0 * tr.period_s(), 200, 0.0), 1e-3, b),
            200);
}

// --- lemniscate ----------------------------------------------------------------------------------

TrajectoryConfig traj_lemniscate() {
  TrajectoryConfig c = traj_config(TrajectoryKind::kLemniscate);
  c.lemniscate.centre_m = Vec2(0.12, 0.10);
  c.lemniscate.width_m = 0.08;
  c.lemniscate.height_m = 0.04;
  c.lemniscate.period_s = 4.0;
  return c;
}

TEST(TrajectoryLemniscate, PassesThroughTheCentreAtZeroAndHalfPeriod) {
  const TrajectoryConfig c = traj_lemniscate();
  const Trajectory tr(c, kTrajRig);
  EXPECT_EQ(tr.at(0.0).y, c.lemniscate.centre_m);
  // sin(pi) in doubles is 1.2e-16, times the half-width.
  EXPECT_LE((tr.at(2.0).y - c.lemniscate.centre_m).norm(), 1e-17);
  EXPECT_GT(tr.at(1.0).y.x() - c.lemniscate.centre_m.x(), 0.039);  // a quarter on: the right
  EXPECT_EQ(tr.period_s(), 4.0);
  // Periodic: the same point a period later (the phase 2 pi t / P rounded: ~1e-15 of it).
  for (const double t : traj_times(0.0, 4.0, 37, 0.0)) {
    EXPECT_LE((tr.at(t + 4.0).y - tr.at(t).y).norm(), 1e-15) << t;
  }
}

// Extents w and h: x and y reach c +- w/2, c +- h/2 at t = P/4, 3P/4 and P/8, 3P/8, which are
// samples of the 2048-point path (multiples of P/2048).
TEST(TrajectoryLemniscate, ExtentsEqualWidthAndHeight) {
  const TrajectoryConfig c = traj_lemniscate();
  const Trajectory tr(c, kTrajRig);
  ASSERT_EQ(tr.path().size(), 2048u);
  Vec2 lo = tr.path().front(), hi = tr.path().front();
  for (const Vec2& p : tr.path()) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  EXPECT_NEAR(hi.x() - lo.x(), c.lemniscate.width_m, 1e-15);
  EXPECT_NEAR(hi.y() - lo.y(), c.lemniscate.height_m, 1e-15);
  EXPECT_NEAR(0.5 * (hi + lo).x(), c.lemniscate.centre_m.x(), 1e-15);
  EXPECT_NEAR(0.5 * (hi + lo).y(), c.lemniscate.centre_m.y(), 1e-15);
}

// a = 2 pi / P: x^(n) is bounded by (w/2) a^n, y^(n) by (h/2) (2 a)^n.
TEST(TrajectoryLemniscate, DerivativesMatchCentralDifferences) {
  const TrajectoryConfig c = traj_lemniscate();
  const Trajectory tr(c, kTrajRig);
  const double a = 2.0 * M_PI / c.lemniscate.period_s;
  const double hw = c.lemniscate.width_m / 2, hh = c.lemniscate.height_m / 2;
  TrajFdBounds b;
  b.y5 = std::max(hw * std::pow(a, 5), hh * std::pow(2 * a, 5));
  b.y6 = std::max(hw * std::pow(a, 6), hh * std::pow(2 * a, 6));
  b.v = std::max(hw * a, hh * 2 * a);
  b.a = std::max(hw * a * a, hh * 4 * a * a);
  EXPECT_EQ(traj_check_derivatives(tr, traj_times(0.0, 12.0, 200, 0.0), 1e-3, b), 200);
}

// --- waypoints: minimum jerk ---------------------------------------------------------------------

// Segment lengths 0.05 m (speed-bound: T_v = 15/8 0.05/0.1 = 0.9375 s > T_a = 0.760 s), 0.005 m
// (acceleration-bound: T_a = sqrt(10/sqrt(3) 0.005/0.5) = 0.240 s > T_v = 0.094 s), a repeated
// point, and 0.0361 m.
TrajectoryConfig traj_min_jerk(double dwell_s) {
  TrajectoryConfig c = traj_config(TrajectoryKind::kWaypoints);
  c.waypoints.points_m = {Vec2(0.10, 0.10), Vec2(0.15, 0.10), Vec2(0.15, 0.105), Vec2(0.15, 0.105),
                          Vec2(0.12, 0.125)};
  c.waypoints.mode = WaypointMode::kMinimumJerk;
  c.waypoints.max_speed_mps = 0.10;
  c.waypoints.max_accel_mps2 = 0.50;
  c.waypoints.dwell_s = dwell_s;
  return c;
}

// The test's own schedule: for each move its start, duration, end points; dwells in between.
struct TrajMove {
  double t0_s, T_s;
  Vec2 from, to;
};
std::vector<TrajMove> traj_schedule(const WaypointsParams& p, double& end_s) {
  std::vector<TrajMove> moves;
  double t = 0.0;
  for (std::size_t i = 0; i + 1 < p.points_m.size(); ++i) {
    t += p.dwell_s;
    const double D = (p.points_m[i + 1] - p.points_m[i]).norm();
    if (D == 0.0) continue;
    const double T = std::max(15.0 / 8.0 * D / p.max_speed_mps,
                              std::sqrt(10.0 / std::sqrt(3.0) * D / p.max_accel_mps2));
    moves.push_back({t, T, p.points_m[i], p.points_m[i + 1]});
    t += T;
  }
  end_s = t;
  return moves;
}

TEST(TrajectoryMinimumJerk, SegmentsStartAndEndAtRestAtTheWaypoints) {
  const TrajectoryConfig c = traj_min_jerk(0.25);
  const Trajectory tr(c, kTrajRig);
  double end_s = 0.0;
  const std::vector<TrajMove> moves = traj_schedule(c.waypoints, end_s);
  ASSERT_EQ(moves.size(), 3u);
  EXPECT_NEAR(tr.duration_s(), end_s, 1e-12);
  EXPECT_EQ(tr.period_s(), 0.0);
  for (const TrajMove& m : moves) {
    const CartesianReference start = tr.at(m.t0_s + 1e-12), end = tr.at(m.t0_s + m.T_s - 1e-12);
    // y - p = O(jerk dt^3), ydot = O(dt^2), yddot = O(dt): all far below these at dt = 1e-12 s.
    EXPECT_LE((start.y - m.from).norm(), 1e-15);
    EXPECT_LE((end.y - m.to).norm(), 1e-15);
    EXPECT_LE(start.ydot.norm() + end.ydot.norm(), 1e-15);
    EXPECT_LE(start.yddot.norm() + end.yddot.norm(), 1e-9);
  }
  // After the end: the last point, at rest, for ever.
  for (const double t : {end_s, end_s + 1.0, 1e6}) {
    EXPECT_EQ(tr.at(t).y, c.waypoints.points_m.back());
    EXPECT_EQ(tr.at(t).ydot, Vec2::Zero());
    EXPECT_EQ(tr.at(t).yddot, Vec2::Zero());
  }
}

// Peak speed 15/8 D/T at tau = 1/2, peak acceleration 10/sqrt(3) D/T^2 at tau = (3 - sqrt 3)/6:
// the binding one equals its limit, and a 0.1 ms sweep never exceeds either.
TEST(TrajectoryMinimumJerk, PeaksMeetTheBindingLimitAndNeverExceedEither) {
  const TrajectoryConfig c = traj_min_jerk(0.0);
  const Trajectory tr(c, kTrajRig);
  const double vmax = c.waypoints.max_speed_mps, amax = c.waypoints.max_accel_mps2;
  double end_s = 0.0;
  const std::vector<TrajMove> moves = traj_schedule(c.waypoints, end_s);
  int speed_bound = 0, accel_bound = 0;
  for (const TrajMove& m : moves) {
    const double D = (m.to - m.from).norm();
    const double peak_v = tr.at(m.t0_s + 0.5 * m.T_s).ydot.norm();
    const double peak_a = tr.at(m.t0_s + (3.0 - std::sqrt(3.0)) / 6.0 * m.T_s).yddot.norm();
    if (15.0 / 8.0 * D / vmax >= std::sqrt(10.0 / std::sqrt(3.0) * D / amax)) {
      EXPECT_NEAR(peak_v / vmax, 1.0, 1e-6);
      EXPECT_LT(peak_a, amax);
      ++speed_bound;
    } else {
      EXPECT_NEAR(peak_a / amax, 1.0, 1e-6);
      EXPECT_LT(peak_v, vmax);
      ++accel_bound;
    }
  }
  EXPECT_EQ(speed_bound, 2);
  EXPECT_EQ(accel_bound, 1);
  for (double t = 0.0; t < end_s; t += 1e-4) {
    ASSERT_LE(tr.at(t).ydot.norm(), vmax * (1 + 1e-12)) << t;
    ASSERT_LE(tr.at(t).yddot.norm(), amax * (1 + 1e-12)) << t;
  }
}

// dwell_s at each point but the last, before leaving it; the repeated point: two dwells, no move.
TEST(TrajectoryMinimumJerk, DwellHoldsStillAtEachPointButTheLast) {
  const double dwell = 0.25;
  const TrajectoryConfig c = traj_min_jerk(dwell);
  const Trajectory tr(c, kTrajRig);
  double end_s = 0.0;
  const std::vector<TrajMove> moves = traj_schedule(c.waypoints, end_s);
  const std::vector<Vec2>& p = c.waypoints.points_m;
  const auto holds = [&](double t0, double t1, const Vec2& at) {
    for (const double t : traj_times(t0, t1, 11, 1e-9)) {
      EXPECT_EQ(tr.at(t).y, at) << t;
      EXPECT_EQ(tr.at(t).ydot, Vec2::Zero()) << t;
      EXPECT_EQ(tr.at(t).yddot, Vec2::Zero()) << t;
    }
  };
  holds(0.0, dwell, p[0]);
  EXPECT_NEAR(moves[0].t0_s, dwell, 1e-15);
  holds(moves[0].t0_s + moves[0].T_s, moves[1].t0_s, p[1]);
  EXPECT_NEAR(moves[1].t0_s - (moves[0].t0_s + moves[0].T_s), dwell, 1e-12);
  holds(moves[1].t0_s + moves[1].T_s, moves[2].t0_s, p[2]);  // p[2] = p[3]: two dwells
  EXPECT_NEAR(moves[2].t0_s - (moves[1].t0_s + moves[1].T_s), 2 * dwell, 1e-12);
  EXPECT_NEAR(tr.duration_s(), moves[2].t0_s + moves[2].T_s, 1e-12);  // none after the last
  EXPECT_GT(tr.at(moves[2].t0_s + 0.1).ydot.norm(), 0.01);
}

// Only repeated points: no move at all. Without a dwell the path is one point of length 0;
// with one it is the dwells (one per point but the last), the path all at that point.
TEST(TrajectoryMinimumJerk, RepeatedPointsOnlyDwell) {
  TrajectoryConfig c = traj_min_jerk(0.0);
  const Vec2 p(0.13, 0.11);
  c.waypoints.points_m = {p, p};
  const Trajectory still(c, kTrajRig);
  EXPECT_EQ(still.duration_s(), 0.0);
  ASSERT_EQ(still.path().size(), 1u);
  EXPECT_EQ(still.at(0.0).y, p);
  EXPECT_EQ(still.at(3.0).ydot, Vec2::Zero());
  const Vec2 q = p + Vec2(0.003, 0.004);  // 5 mm away
  EXPECT_EQ(still.contouring_error(q), (q - p).norm());
  c.waypoints.points_m = {p, p, p};
  c.waypoints.dwell_s = 0.5;
  const Trajectory dwelling(c, kTrajRig);
  EXPECT_EQ(dwelling.duration_s(), 1.0);
  EXPECT_EQ(dwelling.at(0.7).y, p);
  EXPECT_EQ(dwelling.contouring_error(q), (q - p).norm());
}

// y^(5) = 720 D / T^5 on a move (s(tau) is a quintic), y^(6) = 0; dwells are constant.
TEST(TrajectoryMinimumJerk, DerivativesMatchCentralDifferences) {
  const TrajectoryConfig c = traj_min_jerk(0.1);
  const Trajectory tr(c, kTrajRig);
  double end_s = 0.0;
  const std::vector<TrajMove> moves = traj_schedule(c.waypoints, end_s);
  std::vector<double> knots;
  TrajFdBounds b;
  for (const TrajMove& m : moves) {
    knots.insert(knots.end(), {m.t0_s - 0.1, m.t0_s, m.t0_s + m.T_s});
    b.y5 = std::max(b.y5, 720.0 * (m.to - m.from).norm() / std::pow(m.T_s, 5));
  }
  std::sort(knots.begin(), knots.end());
  knots.erase(std::unique(knots.begin(), knots.end()), knots.end());
  b.v = c.waypoints.max_speed_mps;
  b.a = c.waypoints.max_accel_mps2;
  const std::vector<double> times = traj_times_inside(knots);
  EXPECT_EQ(traj_check_derivatives(tr, times, 1e-4, b), static_cast<int>(times.size()));
}

// --- waypoints: spline ---------------------------------------------------------------------------

TrajectoryConfig traj_spline() {
  TrajectoryConfig c = traj_config(TrajectoryKind::kWaypoints);
  c.waypoints.points_m = {Vec2(0.10, 0.10), Vec2(0.14, 0.11), Vec2(0.16, 0.15), Vec2(0.12, 0.17),
                          Vec2(0.09, 0.13)};
  c.waypoints.mode = WaypointMode::kSpline;
  c.waypoints.speed_mps = 0.08;
  c.waypoints.dwell_s = 5.0;  // ignored by the spline
  return c;
}

std::vector<double> traj_chord_knots(const WaypointsParams& p) {
  std::vector<double> t{0.0};
  for (std::size_t i = 1; i < p.points_m.size(); ++i) {
    t.push_back(t.back() + (p.points_m[i] - p.points_m[i - 1]).norm() / p.speed_mps);
  }
  return t;
}

TEST(TrajectorySpline, PassesThroughThePointsAtChordTimesAndStartsAndStopsAtRest) {
  const TrajectoryConfig c = traj_spline();
  const Trajectory tr(c, kTrajRig);
  const std::vector<double> knots = traj_chord_knots(c.waypoints);
  EXPECT_NEAR(tr.duration_s(), knots.back(), 1e-12);  // no dwell
  for (std::size_t i = 0; i < knots.size(); ++i) {
    EXPECT_LE((tr.at(knots[i]).y - c.waypoints.points_m[i]).norm(), 1e-15) << i;
  }
  EXPECT_EQ(tr.at(0.0).ydot, Vec2::Zero());
  // The left limit at the end: ydot -> 0 (clamped), within |yddot| dt.
  EXPECT_LE(tr.at(knots.back() - 1e-9).ydot.norm(), 1e-8);
  EXPECT_EQ(tr.at(knots.back() + 1.0).y, c.waypoints.points_m.back());
  EXPECT_EQ(tr.at(knots.back() + 1.0).ydot, Vec2::Zero());
}

// C2: y, ydot, yddot continuous across every interior knot. One-sided values dt = 1e-9 s apart
// differ by at most dt times the next derivative (|ydot| < 1, |yddot| < 10, |y'''| < 1e3 here),
// while a C1-only joint would jump yddot by O(0.1 m/s^2).
TEST(TrajectorySpline, IsC2AcrossTheKnots) {
  const TrajectoryConfig c = traj_spline();
  const Trajectory tr(c, kTrajRig);
  const std::vector<double> knots = traj_chord_knots(c.waypoints);
  const double dt = 1e-9;
  double largest_yddot = 0.0;
  for (std::size_t i = 1; i + 1 < knots.size(); ++i) {
    const CartesianReference l = tr.at(knots[i] - dt), r = tr.at(knots[i] + dt);
    EXPECT_LE((l.y - r.y).norm(), 2 * dt * 1.0) << i;
    EXPECT_LE((l.ydot - r.ydot).norm(), 2 * dt * 10.0) << i;
    EXPECT_LE((l.yddot - r.yddot).norm(), 2 * dt * 1e3) << i;
    largest_yddot = std::max(largest_yddot, r.yddot.norm());
  }
  EXPECT_GT(largest_yddot, 0.01);  // the accelerations compared are not all zero
}

// Two points: the clamped cubic is the rest-to-rest 3 tau^2 - 2 tau^3.
TEST(TrajectorySpline, TwoPointsGiveTheRestToRestCubic) {
  TrajectoryConfig c = traj_spline();
  c.waypoints.points_m = {Vec2(0.10, 0.10), Vec2(0.13, 0.14)};  // 0.05 m: 0.625 s at 0.08 m/s
  const Trajectory tr(c, kTrajRig);
  const double T = 0.625;
  EXPECT_NEAR(tr.duration_s(), T, 1e-15);
  for (const double tau : {0.1, 0.25, 0.5, 0.8}) {
    const double s = 3 * tau * tau - 2 * tau * tau * tau, sd = (6 * tau - 6 * tau * tau) / T;
    const Vec2 d = c.waypoints.points_m[1] - c.waypoints.points_m[0];
    EXPECT_LE((tr.at(tau * T).y - (c.waypoints.points_m[0] + s * d)).norm(), 1e-15) << tau;
    EXPECT_LE((tr.at(tau * T).ydot - sd * d).norm(), 1e-14) << tau;
  }
}

// A cubic spline is a cubic on each interval: y^(5) = y^(6) = 0 there.
TEST(TrajectorySpline, DerivativesMatchCentralDifferences) {
  const TrajectoryConfig c = traj_spline();
  const Trajectory tr(c, kTrajRig);
  const std::vector<double> times = traj_times_inside(traj_chord_knots(c.waypoints));
  EXPECT_EQ(traj_check_derivatives(tr, times, 1e-4, TrajFdBounds{}),
            static_cast<int>(times.size()));
}

TEST(TrajectorySpline, RefusesRepeatedConsecutivePointsAndTooFewPoints) {
  TrajectoryConfig c = traj_spline();
  c.waypoints.points_m = {Vec2(0.1, 0.1), Vec2(0.12, 0.1), Vec2(0.12, 0.1)};
  try {
    const Trajectory tr(c, kTrajRig);
    ADD_FAILURE() << "a repeated point was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "waypoints: points 2 and 3 are the same (a spline needs distinct consecutive "
                 "points)");
  }
  c.waypoints.points_m = {Vec2(0.1, 0.1)};
  EXPECT_THROW(Trajectory(c, kTrajRig), std::invalid_argument);
  c.waypoints.mode = WaypointMode::kMinimumJerk;
  EXPECT_THROW(Trajectory(c, kTrajRig), std::invalid_argument);
}

}  // namespace
}  // namespace armctl
