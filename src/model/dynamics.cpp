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
  // The plant integrator calls this 4 times per RK4 step, so it is written out: one sin/cos
  // pair for M-bar (44) and C-bar (45), and Cramer's rule for the 2x2 solve (M-bar is not
  // symmetric). The same terms as inertia(), coriolis(), viscous() and coulomb() above; a unit
  // test checks that M(q) qddot + C qdot + Fv qdot + f_cl = u holds to rounding.
  const double s2 = std::sin(q(1));
  const double c2 = std::cos(q(1));
  const double m11 = th_[0] + 2.0 * th_[1] * c2;
  const double m12 = th_[2] + th_[1] * c2;
  const double m21 = th_[3] + th_[4] * c2;
  const double m22 = th_[5];
  const double v1 = qdot(0), v2 = qdot(1);
  const double cv1 = -th_[1] * s2 * (v2 * v1 + (v1 + v2) * v2);
  const double cv2 = th_[4] * s2 * v1 * v1;
  const Vec2 f = coulomb(qdot);
  const double r1 = u(0) - cv1 - th_[6] * v1 - f(0);
  const double r2 = u(1) - cv2 - th_[7] * v2 - f(1);
  const double inv_det = 1.0 / (m11 * m22 - m12 * m21);
  return {(m22 * r1 - m12 * r2) * inv_det, (m11 * r2 - m21 * r1) * inv_det};
}

}  // namespace armctl
