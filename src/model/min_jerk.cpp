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

namespace {
bool plan_within(const CartesianReference& from, const CartesianReference& to, double v_lim,
                 double a_lim, double max_duration_s, MinJerkMove& out) noexcept;
}  // namespace

bool MinJerkMove::plan(const CartesianReference& from, const CartesianReference& to,
                       double max_speed_mps, double max_accel_mps2, double max_duration_s,
                       MinJerkMove& out) noexcept {
  const double v_lim = std::max(max_speed_mps, 1.05 * std::max(to.ydot.norm(), from.ydot.norm()));
  const double a_end = std::max(to.yddot.norm(), from.yddot.norm());
  if (plan_within(from, to, v_lim, std::max(max_accel_mps2, 1.05 * a_end), max_duration_s, out))
    return true;
  // An end acceleration reached at rest (a clamped spline's start): its part of the quintic adds
  // a speed that grows with the duration, so no duration may keep within max_speed_mps. Such a
  // trajectory starts with a step in acceleration from rest in any case: arrive at rest with
  // none, and let the trajectory take its first step.
  if (to.ydot.norm() > 1e-6 || a_end == 0.0) return false;
  CartesianReference at_rest = to;
  at_rest.yddot.setZero();
  return plan_within(from, at_rest, v_lim, std::max(max_accel_mps2, 1.05 * from.yddot.norm()),
                     max_duration_s, out);
}

namespace {
bool plan_within(const CartesianReference& from, const CartesianReference& to, double v_lim,
                 double a_lim, double max_duration_s, MinJerkMove& out) noexcept {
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

}  // namespace

}  // namespace armctl
