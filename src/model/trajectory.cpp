#include "model/trajectory.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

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

namespace {

// The sampled path (the report's figure and the contouring error's polyline): a periodic
// path's chord error with 2048 points is (pi / 2048)^2 / 2 ~ 1.2e-6 of its radius of curvature.
constexpr int kPeriodicPathPoints = 2048;
constexpr double kFinitePathStep_s = 0.005;  // [s]
constexpr int kFinitePathMaxPoints = 4096;

}  // namespace

Trajectory::Trajectory(const TrajectoryConfig& c, const RigParams& model)
    : kind_(c.kind), circle_(c.circle()), kin_(model) {
  double own_length_s = 0.0;
  switch (kind_) {
    case TrajectoryKind::kCircle:
    case TrajectoryKind::kLemniscate:
    case TrajectoryKind::kJointFourier:
      own_length_s = build_periodic(c);
      break;
    case TrajectoryKind::kWaypoints:
      own_length_s = build_waypoints(c.waypoints);
      break;
    case TrajectoryKind::kFile:
      own_length_s = build_file(c.file);
      break;
    default:
      throw std::invalid_argument("trajectory: unknown kind " +
                                  std::to_string(static_cast<int>(kind_)));
  }
  set_duration(c, own_length_s);
  sample_path(own_length_s);
}

void Trajectory::set_duration(const TrajectoryConfig& c, double own_length_s) noexcept {
  if (period_s_ > 0.0) {
    duration_s_ = std::numeric_limits<double>::infinity();
    if (c.laps > 0) duration_s_ = c.laps * period_s_;
    if (c.duration_s > 0.0) duration_s_ = std::min(duration_s_, c.duration_s);
    return;
  }
  duration_s_ = own_length_s;
  if (c.duration_s > 0.0) duration_s_ = std::min(duration_s_, c.duration_s);
}

void Trajectory::sample_path(double own_length_s) {
  std::vector<Vec2> points;
  if (period_s_ > 0.0) {
    points.reserve(kPeriodicPathPoints);
    for (int i = 0; i < kPeriodicPathPoints; ++i) {
      points.push_back(at(period_s_ * i / kPeriodicPathPoints).y);
    }
    path_polyline_ = Polyline(std::move(points), true);
    return;
  }
  if (!(own_length_s > 0.0)) {  // a path of one point (every waypoint the same)
    points.push_back(at(0.0).y);
    path_polyline_ = Polyline(std::move(points), false);
    return;
  }
  const double steps = std::ceil(own_length_s / kFinitePathStep_s);
  const int n = static_cast<int>(std::clamp(steps + 1.0, 2.0, double{kFinitePathMaxPoints}));
  points.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i + 1 < n; ++i) points.push_back(at(own_length_s * i / (n - 1)).y);
  points.push_back(at(own_length_s).y);  // the end exactly, not i / (n - 1) rounded
  path_polyline_ = Polyline(std::move(points), false);
}

CartesianReference Trajectory::at(double t_s) const noexcept {
  switch (kind_) {
    case TrajectoryKind::kCircle:
      return circle_.at(t_s);
    case TrajectoryKind::kLemniscate:
      return lemniscate_at(t_s);
    case TrajectoryKind::kWaypoints:
    case TrajectoryKind::kFile:
      return pieces_.at(t_s);
    case TrajectoryKind::kJointFourier:
      return joint_fourier_at(t_s);
  }
  return {};
}

double Trajectory::contouring_error(const Vec2& y) const noexcept {
  if (kind_ == TrajectoryKind::kCircle) return circle_.contouring_error(y);
  return path_polyline_.distance(y);
}

int Trajectory::file_row_at(double t_s) const noexcept {
  return kind_ == TrajectoryKind::kFile ? pieces_.row_at(t_s) : 0;
}

}  // namespace armctl
