#include "identification/regressor.h"

#include <cmath>

namespace armctl {

namespace {
// (47): the same smooth sign as model/dynamics.cpp, whose slope is the model's, not a fit's.
constexpr double kCoulombSharpness = 50.0;  // [s/rad]

// theta_9 / theta_10 (joint 1) and theta_11 / theta_12 (joint 2): f = theta_pos tanh(50 v) for
// v >= 0, theta_neg tanh(50 v) below.
void coulomb_columns(double v, int positive_column, int row, RegressorRows& y) noexcept {
  const double s = std::tanh(kCoulombSharpness * v);
  y(row, positive_column) = v >= 0.0 ? s : 0.0;
  y(row, positive_column + 1) = v >= 0.0 ? 0.0 : s;
}
}  // namespace

RegressorRows regressor(const Vec2& q, const Vec2& qdot, const Vec2& qddot) noexcept {
  const double c2 = std::cos(q(1)), s2 = std::sin(q(1));
  const double v1 = qdot(0), v2 = qdot(1), a1 = qddot(0), a2 = qddot(1);
  RegressorRows y = RegressorRows::Zero();
  // Row 1, (44)-(47): M11 = theta_1 + 2 theta_2 c2, M12 = theta_3 + theta_2 c2,
  // (C qdot)_1 = -theta_2 s2 (2 v1 v2 + v2^2).
  y(0, 0) = a1;
  y(0, 1) = c2 * (2.0 * a1 + a2) - s2 * (2.0 * v1 * v2 + v2 * v2);
  y(0, 2) = a2;
  y(0, 6) = v1;
  coulomb_columns(v1, 8, 0, y);
  // Row 2: M21 = theta_4 + theta_5 c2, M22 = theta_6, (C qdot)_2 = theta_5 s2 v1^2.
  y(1, 3) = a1;
  y(1, 4) = c2 * a1 + s2 * v1 * v1;
  y(1, 5) = a2;
  y(1, 7) = v2;
  coulomb_columns(v2, 10, 1, y);
  return y;
}

void regressor_split(const Vec2& q, const Vec2& qdot, RegressorRows& ya,
                     RegressorRows& yb) noexcept {
  const double c2 = std::cos(q(1)), s2 = std::sin(q(1));
  const double v1 = qdot(0), v2 = qdot(1);
  ya.setZero();
  yb.setZero();
  // d/dt [c2 (2 v1 + v2)] = c2 (2 a1 + a2) - s2 v2 (2 v1 + v2): the whole theta_2 column.
  ya(0, 0) = v1;
  ya(0, 1) = c2 * (2.0 * v1 + v2);
  ya(0, 2) = v2;
  yb(0, 6) = v1;
  coulomb_columns(v1, 8, 0, yb);
  // d/dt [c2 v1] = c2 a1 - s2 v2 v1, so c2 a1 + s2 v1^2 = d/dt [c2 v1] + s2 v1 (v1 + v2).
  ya(1, 3) = v1;
  ya(1, 4) = c2 * v1;
  ya(1, 5) = v2;
  yb(1, 4) = s2 * v1 * (v1 + v2);
  yb(1, 7) = v2;
  coulomb_columns(v2, 10, 1, yb);
}

const char* theta_name(int index) noexcept {
  static constexpr const char* kNames[12] = {"theta_1", "theta_2",  "theta_3",  "theta_4",
                                             "theta_5", "theta_6",  "theta_7",  "theta_8",
                                             "theta_9", "theta_10", "theta_11", "theta_12"};
  return index >= 0 && index < 12 ? kNames[index] : "theta_?";
}

}  // namespace armctl
