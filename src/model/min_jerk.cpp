#include "model/min_jerk.h"

#include <algorithm>
#include <cmath>

namespace armctl {

MinJerkMove::MinJerkMove(const CartesianReference& from, const CartesianReference& to,
                         double duration_s) noexcept
    : duration_s_(duration_s) {
  // The quintic's three free coefficients from the end conditions, written in T powers
  // (the standard solution of the 3x3 system for c3, c4, c5).
  const double t = duration_s, t2 = t * t, t3 = t2 * t, t4 = t3 * t, t5 = t4 * t;
  const Vec2 dx = to.y - from.y;
  c_[0] = from.y;
  c_[1] = from.ydot;
  c_[2] = 0.5 * from.yddot;
  c_[3] =
      (20.0 * dx - (8.0 * to.ydot + 12.0 * from.ydot) * t - (3.0 * from.yddot - to.yddot) * t2) /
      (2.0 * t3);
  c_[4] = (-30.0 * dx + (14.0 * to.ydot + 16.0 * from.ydot) * t +
           (3.0 * from.yddot - 2.0 * to.yddot) * t2) /
          (2.0 * t4);
  c_[5] = (12.0 * dx - 6.0 * (to.ydot + from.ydot) * t - (from.yddot - to.yddot) * t2) / (2.0 * t5);
}

CartesianReference MinJerkMove::at(double t_s) const noexcept {
  CartesianReference r;
  if (t_s > duration_s_) {
    const CartesianReference end = at(duration_s_);
    const double dt = t_s - duration_s_;
    r.y = end.y + end.ydot * dt + 0.5 * end.yddot * dt * dt;
    r.ydot = end.ydot + end.yddot * dt;
    r.yddot = end.yddot;
    return r;
  }
  const double t = std::max(t_s, 0.0);
  // Horner's rule for x, xdot, xddot.
  r.y = ((((c_[5] * t + c_[4]) * t + c_[3]) * t + c_[2]) * t + c_[1]) * t + c_[0];
  r.ydot = (((5.0 * c_[5] * t + 4.0 * c_[4]) * t + 3.0 * c_[3]) * t + 2.0 * c_[2]) * t + c_[1];
  r.yddot = ((20.0 * c_[5] * t + 12.0 * c_[4]) * t + 6.0 * c_[3]) * t + 2.0 * c_[2];
  return r;
}

bool MinJerkMove::plan(const CartesianReference& from, const CartesianReference& to,
                       double max_speed_mps, double max_accel_mps2, double max_duration_s,
                       MinJerkMove& out) noexcept {
  const double v_lim = std::max(max_speed_mps, 1.05 * std::max(to.ydot.norm(), from.ydot.norm()));
  const double a_lim =
      std::max(max_accel_mps2, 1.05 * std::max(to.yddot.norm(), from.yddot.norm()));
  const double d = (to.y - from.y).norm();
  // The rest-to-rest minimum: peak speed 15/8 d/T, peak acceleration 10/sqrt(3) d/T^2; and at
  // least the time to reach the end speed at the acceleration limit.
  double t = std::max({1.875 * d / v_lim, std::sqrt(5.7735026919 * d / a_lim),
                       to.ydot.norm() / a_lim, from.ydot.norm() / a_lim, 1e-3});
  constexpr int kSamples = 128;
  for (int candidate = 0; candidate < 200 && t <= max_duration_s; ++candidate, t *= 1.05) {
    const MinJerkMove m(from, to, t);
    bool within = true;
    for (int i = 0; i <= kSamples && within; ++i) {
      const CartesianReference r = m.at(t * i / kSamples);
      within = r.ydot.norm() <= v_lim && r.yddot.norm() <= a_lim;
    }
    if (within) {
      out = m;
      return true;
    }
  }
  return false;
}

}  // namespace armctl
