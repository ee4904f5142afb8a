// Kinematics of the planar two-link arm (Section 4.1, with the typos of the text corrected:
// see docs/paper-notes.md items 1 and 2).
//
//   h(q) = [  l1 sin q1 + l2 sin(q1 + q2) ]        J(q) = dh/dq
//          [ -l1 cos q1 - l2 cos(q1 + q2) ]
//
// Angles in [rad], positions in [m]. q1 is measured from the negative y2 axis, q2 relative to
// link 1, so q = [45, 90] degrees puts the tip at about (0.173, 0.011) m.
#pragma once

#include <Eigen/Core>

#include "model/rig_params.h"

namespace armctl {

using Vec2 = Eigen::Vector2d;
using Mat2 = Eigen::Matrix2d;

class Kinematics {
 public:
  Kinematics(double l1_m, double l2_m) noexcept : l1_(l1_m), l2_(l2_m) {}
  explicit Kinematics(const RigParams& p) noexcept : Kinematics(p.l1_m, p.l2_m) {}

  [[nodiscard]] Vec2 forward(const Vec2& q) const noexcept;   // h(q) [m]
  [[nodiscard]] Mat2 jacobian(const Vec2& q) const noexcept;  // J(q) [m/rad]
  // dJ/dt along the joint velocity v [rad/s]: sum_i dJ/dq_i v_i  [m/(rad s)]
  [[nodiscard]] Mat2 jacobian_dot(const Vec2& q, const Vec2& v) const noexcept;
  // det J = l1 l2 sin q2 [m^2/rad^2]; zero at the stretched and folded postures.
  [[nodiscard]] double jacobian_det(const Vec2& q) const noexcept;

  // Inverse kinematics (50), elbow branch q2 in [0, pi]. Written with atan2 so that it holds in
  // every quadrant (the paper's tan^-1(y2/y1) is its first-quadrant form). Returns false if y is
  // out of reach (|y| > l1 + l2 or |y| < |l1 - l2|), leaving q untouched.
  [[nodiscard]] bool inverse(const Vec2& y, Vec2& q) const noexcept;

  [[nodiscard]] double l1() const noexcept { return l1_; }
  [[nodiscard]] double l2() const noexcept { return l2_; }
  [[nodiscard]] double reach_max() const noexcept { return l1_ + l2_; }
  [[nodiscard]] double reach_min() const noexcept { return l1_ > l2_ ? l1_ - l2_ : l2_ - l1_; }

 private:
  double l1_;
  double l2_;
};

// Joint-space reference from a Cartesian one, (50)-(52): q_d = h^-1(y_d),
// qdot_d = J(q_d)^-1 ydot_d, qddot_d = d/dt(J^-1) ydot_d + J^-1 yddot_d
// with d/dt(J^-1) = -J^-1 Jdot(q_d, qdot_d) J^-1 (J is square: docs/paper-notes.md).
struct JointReference {
  Vec2 q;      // [rad]
  Vec2 qdot;   // [rad/s]
  Vec2 qddot;  // [rad/s^2]
};
[[nodiscard]] bool joint_reference(const Kinematics& kin, const Vec2& yd, const Vec2& yd_dot,
                                   const Vec2& yd_ddot, JointReference& out) noexcept;

}  // namespace armctl
