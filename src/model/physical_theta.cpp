#include "model/physical_theta.h"

#include <cmath>
#include <cstdio>

namespace armctl {

namespace {

constexpr double kDegPerRad = 180.0 / M_PI;

std::string format(const char* fmt, double a, double b = 0.0, double c = 0.0, double d = 0.0) {
  char buf[400];
  std::snprintf(buf, sizeof buf, fmt, a, b, c, d);
  return buf;
}

// The smallest of p(c) = a0 + a1 c + a2 c^2 over c in [-1, 1], and where: at an end, or at the
// vertex -a1 / (2 a2) when the parabola opens upwards and the vertex lies inside.
struct Minimum {
  double value;
  double cos_q2;
};
Minimum minimum_over_cos(double a0, double a1, double a2) {
  const auto p = [&](double c) { return a0 + a1 * c + a2 * c * c; };
  Minimum m{p(-1.0), -1.0};
  if (p(1.0) < m.value) m = {p(1.0), 1.0};
  if (a2 > 0.0) {
    const double c = -a1 / (2.0 * a2);
    if (c > -1.0 && c < 1.0 && p(c) < m.value) m = {p(c), c};
  }
  return m;
}

void check_entries(const ThetaVector& th, std::vector<std::string>& out) {
  for (int k = 0; k < 12; ++k) {
    const double v = th[static_cast<std::size_t>(k)];
    if (v > 0.0 && std::isfinite(v)) continue;
    std::string s = "theta_" + std::to_string(k + 1);
    s += format(std::isfinite(v) ? " = %.4g is not positive (" : " = %g is not a finite number (",
                v);
    out.push_back(s + theta_role(k) + ")");
  }
}

// M-bar (44) at every q2: its diagonal, then its determinant (the header's closed forms).
void check_inertia(const ThetaVector& th, std::vector<std::string>& out) {
  const double t1 = th[0], t2 = th[1], t3 = th[2], t4 = th[3], t5 = th[4], t6 = th[5];
  const Minimum m11 = minimum_over_cos(t1, 2.0 * t2, 0.0);
  if (!(m11.value > 0.0)) {
    out.push_back(
        format("M-bar_11 = theta_1 + 2 theta_2 cos q2 is %.4g at q2 = %.0f deg (theta_1 = %.4g, "
               "theta_2 = %.4g): M-bar (44) is not positive definite there",
               m11.value, std::acos(m11.cos_q2) * kDegPerRad, t1, t2));
  }
  if (!(t6 > 0.0)) return;  // M-bar_22 = theta_6: named by check_entries
  const Minimum det =
      minimum_over_cos(t1 * t6 - t3 * t4, 2.0 * t2 * t6 - t3 * t5 - t2 * t4, -t2 * t5);
  if (!(det.value > 0.0)) {
    const double c = det.cos_q2;
    out.push_back(format(
        "det M-bar = (theta_1 + 2 theta_2 cos q2) theta_6 - (theta_3 + theta_2 cos q2) "
        "(theta_4 + theta_5 cos q2) is %.4g at q2 = %.1f deg: the off-diagonal product %.4g is "
        "not below the diagonal's %.4g, so M-bar (44) is not positive definite there (the model "
        "has no forward dynamics)",
        det.value, std::acos(c) * kDegPerRad, (t3 + t2 * c) * (t4 + t5 * c),
        (t1 + 2.0 * t2 * c) * t6));
  }
}

}  // namespace

const char* theta_role(int index) noexcept {
  static constexpr const char* kRoles[12] = {
      "the inertia of M-bar_11",
      "the inertia coupling of M-bar_11 and M-bar_12 through cos q2",
      "the inertia of M-bar_12",
      "the inertia of M-bar_21",
      "the inertia coupling of M-bar_21 through cos q2",
      "the inertia of M-bar_22",
      "the viscous friction of joint 1",
      "the viscous friction of joint 2",
      "the Coulomb friction of joint 1, qdot > 0",
      "the Coulomb friction of joint 1, qdot < 0",
      "the Coulomb friction of joint 2, qdot > 0",
      "the Coulomb friction of joint 2, qdot < 0"};
  return index >= 0 && index < 12 ? kRoles[index] : "no parameter";
}

std::vector<std::string> physical_theta_problems(const ThetaVector& theta) {
  std::vector<std::string> out;
  check_entries(theta, out);
  for (const double v : theta) {
    if (!std::isfinite(v)) return out;  // no determinant of infinities to speak of
  }
  check_inertia(theta, out);
  return out;
}

}  // namespace armctl
