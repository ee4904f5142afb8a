// Checks shared by the trajectory tests (test_trajectory_*.cpp): derivatives against central
// differences of Trajectory::at, and the times to check them at.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "model/trajectory.h"
#include "support/test_support.h"

namespace armctl::test {

inline const RigParams kTrajRig{};

inline TrajectoryConfig traj_config(TrajectoryKind kind) {
  TrajectoryConfig c;
  c.kind = kind;
  return c;
}

inline double traj_max_abs(const Vec2& v) { return v.cwiseAbs().maxCoeff(); }

// --- derivatives against central differences ---------------------------------------------------
//
// The five-point stencil f'(t) ~ [f(t-2s) - 8 f(t-s) + 8 f(t+s) - f(t+2s)] / (12 s) has the
// truncation error s^4/30 f^(5)(xi). If each evaluation of f is off by at most delta (its own
// rounding, plus the rounding of t +- s, which moves it by eps |t| |f'|), the stencil adds at most
// (1 + 8 + 8 + 1) / 12 delta / s = 1.5 delta / s. Applied to y (against ydot) and to ydot
// (against yddot), per component; the bounds below are per component too.
struct TrajFdBounds {
  double y5 = 0.0;         // |d^5 y / dt^5| [m/s^5]
  double y6 = 0.0;         // |d^6 y / dt^6| [m/s^6]
  double y = 0.3;          // |y| [m] (every reachable point: l1 + l2 = 0.245 m)
  double v = 1.0;          // |ydot| [m/s]
  double a = 10.0;         // |yddot| [m/s^2]
  double rounding = 16.0;  // one evaluation's error in units of eps times the magnitude
};

// Checks ydot and yddot at every t of times (each at least 2 s from any non-smooth point);
// returns the number of times checked, so that a caller can see it was not vacuous.
inline int traj_check_derivatives(const Trajectory& tr, const std::vector<double>& times, double s,
                                  const TrajFdBounds& b) {
  int checked = 0;
  for (const double t : times) {
    const CartesianReference r = tr.at(t);
    const CartesianReference m2 = tr.at(t - 2 * s), m1 = tr.at(t - s);
    const CartesianReference p1 = tr.at(t + s), p2 = tr.at(t + 2 * s);
    const Vec2 fd_v = (m2.y - 8.0 * m1.y + 8.0 * p1.y - p2.y) / (12.0 * s);
    const Vec2 fd_a = (m2.ydot - 8.0 * m1.ydot + 8.0 * p1.ydot - p2.ydot) / (12.0 * s);
    const double s4 = s * s * s * s;
    const double delta_y = b.rounding * kEps * (b.y + std::fabs(t) * b.v);
    const double delta_v = b.rounding * kEps * (b.v + std::fabs(t) * b.a);
    const double tol_v = s4 / 30.0 * b.y5 + 1.5 * delta_y / s;
    const double tol_a = s4 / 30.0 * b.y6 + 1.5 * delta_v / s;
    EXPECT_LE(traj_max_abs(fd_v - r.ydot), tol_v) << "ydot at t = " << t;
    EXPECT_LE(traj_max_abs(fd_a - r.yddot), tol_a) << "yddot at t = " << t;
    ++checked;
  }
  return checked;
}

// n times spread over [t0, t1], away from both ends by margin.
inline std::vector<double> traj_times(double t0, double t1, int n, double margin) {
  std::vector<double> out;
  out.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) out.push_back(t0 + margin + (t1 - t0 - 2 * margin) * i / (n - 1));
  return out;
}

// Times inside each interval [knots_i, knots_i+1] at fractions 0.1 .. 0.9.
inline std::vector<double> traj_times_inside(const std::vector<double>& knots) {
  std::vector<double> out;
  for (std::size_t i = 0; i + 1 < knots.size(); ++i) {
    for (const double f : {0.1, 0.3, 0.5, 0.7, 0.9}) {
      out.push_back(knots[i] + f * (knots[i + 1] - knots[i]));
    }
  }
  return out;
}

}  // namespace armctl::test
