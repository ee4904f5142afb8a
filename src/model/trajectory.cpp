#include "model/trajectory.h"

#include <cmath>
#include <stdexcept>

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

const char* to_string(TrajectoryKind k) noexcept {
  switch (k) {
    case TrajectoryKind::kCircle:
      return "circle";
    case TrajectoryKind::kLemniscate:
      return "lemniscate";
    case TrajectoryKind::kWaypoints:
      return "waypoints";
    case TrajectoryKind::kFile:
      return "file";
    case TrajectoryKind::kJointFourier:
      return "joint_fourier";
  }
  return "unknown";
}

// INTERIM (replaced by the trajectory kinds' implementation): the circle only.
Trajectory::Trajectory(const TrajectoryConfig& c, const RigParams& model)
    : kind_(c.kind), circle_(c.circle()), kin_(model) {
  if (c.kind != TrajectoryKind::kCircle) throw std::invalid_argument("trajectory kind not built");
  period_s_ = 2.0 * M_PI * c.radius_m / c.speed_mps;
  if (c.laps > 0) duration_s_ = c.laps * period_s_;
  if (c.duration_s > 0.0) duration_s_ = c.duration_s;
  for (int i = 0; i < 1024; ++i) path_.push_back(circle_.at(period_s_ * i / 1024.0).y);
}

CartesianReference Trajectory::at(double t_s) const noexcept { return circle_.at(t_s); }

double Trajectory::contouring_error(const Vec2& y) const noexcept {
  return circle_.contouring_error(y);
}

int Trajectory::file_row_at(double) const noexcept { return 0; }

}  // namespace armctl
