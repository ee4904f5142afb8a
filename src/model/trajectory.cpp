#include "model/trajectory.h"

#include <cmath>

namespace armctl {

CartesianReference CircleTrajectory::at(double t_s) const noexcept {
  const double w = p_.speed_mps / p_.radius_m;  // [rad/s]
  const double s = std::sin(w * t_s), c = std::cos(w * t_s);
  const double r = p_.radius_m;
  CartesianReference ref;
  ref.y = p_.centre_m + Vec2(r * s, r * c);
  ref.ydot = Vec2(r * w * c, -r * w * s);
  ref.yddot = Vec2(-r * w * w * s, -r * w * w * c);
  return ref;
}

double CircleTrajectory::contouring_error(const Vec2& y) const noexcept {
  return p_.radius_m - (y - p_.centre_m).norm();
}

}  // namespace armctl
