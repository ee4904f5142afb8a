#include "model/kinematics.h"

#include <Eigen/LU>
#include <cmath>

namespace armctl {

Vec2 Kinematics::forward(const Vec2& q) const noexcept {
  const double q12 = q(0) + q(1);
  return {l1_ * std::sin(q(0)) + l2_ * std::sin(q12), -l1_ * std::cos(q(0)) - l2_ * std::cos(q12)};
}

Mat2 Kinematics::jacobian(const Vec2& q) const noexcept {
  const double q12 = q(0) + q(1);
  const double c1 = std::cos(q(0)), s1 = std::sin(q(0));
  const double c12 = std::cos(q12), s12 = std::sin(q12);
  Mat2 j;
  j << l1_ * c1 + l2_ * c12, l2_ * c12,  //
      l1_ * s1 + l2_ * s12, l2_ * s12;
  return j;
}

Mat2 Kinematics::jacobian_dot(const Vec2& q, const Vec2& v) const noexcept {
  const double q12 = q(0) + q(1);
  const double v12 = v(0) + v(1);
  const double c1 = std::cos(q(0)), s1 = std::sin(q(0));
  const double c12 = std::cos(q12), s12 = std::sin(q12);
  Mat2 jd;
  jd << -l1_ * s1 * v(0) - l2_ * s12 * v12, -l2_ * s12 * v12,  //
      l1_ * c1 * v(0) + l2_ * c12 * v12, l2_ * c12 * v12;
  return jd;
}

double Kinematics::jacobian_det(const Vec2& q) const noexcept { return l1_ * l2_ * std::sin(q(1)); }

bool Kinematics::inverse(const Vec2& y, Vec2& q) const noexcept {
  const double r2 = y.squaredNorm();
  const double c2 = (r2 - l1_ * l1_ - l2_ * l2_) / (2.0 * l1_ * l2_);
  if (!(c2 >= -1.0 && c2 <= 1.0)) return false;  // also rejects NaN
  const double q2 = std::acos(c2);
  const double q1 = M_PI / 2.0 + std::atan2(y(1), y(0)) -
                    std::atan2(l2_ * std::sin(q2), l1_ + l2_ * std::cos(q2));
  q << q1, q2;
  return true;
}

bool joint_reference(const Kinematics& kin, const Vec2& yd, const Vec2& yd_dot, const Vec2& yd_ddot,
                     JointReference& out) noexcept {
  Vec2 q;
  if (!kin.inverse(yd, q)) return false;
  const Mat2 j_inv = kin.jacobian(q).inverse();
  out.q = q;
  out.qdot = j_inv * yd_dot;
  out.qddot = -j_inv * (kin.jacobian_dot(q, out.qdot) * out.qdot) + j_inv * yd_ddot;
  return true;
}

}  // namespace armctl
