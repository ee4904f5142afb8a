#include "model/dynamics.h"

#include <Eigen/LU>
#include <cmath>

namespace armctl {

namespace {
// (47): the slope 50 s/rad of tanh is the paper's smooth stand-in for sign(qdot).
constexpr double kCoulombSharpness = 50.0;  // [s/rad]
}  // namespace

Mat2 Dynamics::inertia(const Vec2& q) const noexcept {
  const double c2 = std::cos(q(1));
  Mat2 m;
  m << th_[0] + 2.0 * th_[1] * c2, th_[2] + th_[1] * c2,  //
      th_[3] + th_[4] * c2, th_[5];
  return m;
}

Mat2 Dynamics::coriolis(const Vec2& q, const Vec2& qdot) const noexcept {
  const double s2 = std::sin(q(1));
  Mat2 c;
  c << -th_[1] * s2 * qdot(1), -th_[1] * s2 * (qdot(0) + qdot(1)),  //
      th_[4] * s2 * qdot(0), 0.0;
  return c;
}

Mat2 Dynamics::viscous() const noexcept {
  Mat2 f;
  f << th_[6], 0.0, 0.0, th_[7];
  return f;
}

Vec2 Dynamics::coulomb(const Vec2& qdot) const noexcept {
  const double f1 = (qdot(0) >= 0.0 ? th_[8] : th_[9]) * std::tanh(kCoulombSharpness * qdot(0));
  const double f2 = (qdot(1) >= 0.0 ? th_[10] : th_[11]) * std::tanh(kCoulombSharpness * qdot(1));
  return {f1, f2};
}

Vec2 Dynamics::nonlinear_terms(const Vec2& q, const Vec2& w) const noexcept {
  return coriolis(q, w) * w + viscous() * w + coulomb(w);
}

Vec2 Dynamics::acceleration(const Vec2& q, const Vec2& qdot, const Vec2& u) const noexcept {
  return inertia(q).inverse() * (u - nonlinear_terms(q, qdot));
}

}  // namespace armctl
