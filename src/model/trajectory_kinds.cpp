// The kinds other than the circle: their construction (checks, segments, period) and the
// closed-form ones' evaluation. model/trajectory.cpp holds what all kinds share.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "model/trajectory.h"

namespace armctl {

namespace {

[[noreturn]] void refuse(const std::string& what) { throw std::invalid_argument(what); }

void require_positive(double v, const char* what) {
  if (!(std::isfinite(v) && v > 0.0)) refuse(std::string(what) + " must be positive and finite");
}

void require_finite(const Vec2& v, const std::string& what) {
  if (!v.allFinite()) refuse(what + " is not finite");
}

void check_fourier(const JointFourierParams& p) {
  require_positive(p.base_hz, "joint_fourier: base_hz");
  for (int j = 0; j < 2; ++j) {
    for (const auto* coefficients : {&p.sin_rad[j], &p.cos_rad[j]}) {
      for (const double a : *coefficients) {
        if (!std::isfinite(a)) refuse("joint_fourier: a coefficient is not finite");
      }
    }
  }
  require_finite(p.offset_rad, "joint_fourier: offset_rad");
}

// Knot times of the waypoints spline: the cumulative chord length over the mean speed.
std::vector<double> chord_times_s(const std::vector<Vec2>& points, double speed_mps) {
  std::vector<double> t_s(points.size(), 0.0);
  for (std::size_t i = 1; i < points.size(); ++i) {
    const double chord_m = (points[i] - points[i - 1]).norm();
    if (!(chord_m > 0.0)) {
      refuse("waypoints: points " + std::to_string(i) + " and " + std::to_string(i + 1) +
             " are the same (a spline needs distinct consecutive points)");
    }
    t_s[i] = t_s[i - 1] + chord_m / speed_mps;
  }
  return t_s;
}

}  // namespace

double Trajectory::build_periodic(const TrajectoryConfig& c) {
  switch (kind_) {
    case TrajectoryKind::kCircle:
      require_positive(c.radius_m, "circle: radius_m");
      require_positive(c.speed_mps, "circle: speed_mps");
      period_s_ = 2.0 * M_PI * c.radius_m / c.speed_mps;  // one lap of 2 pi r0 at v0
      break;
    case TrajectoryKind::kLemniscate:
      require_positive(c.lemniscate.period_s, "lemniscate: period_s");
      require_finite(c.lemniscate.centre_m, "lemniscate: centre_m");
      if (!std::isfinite(c.lemniscate.width_m) || !std::isfinite(c.lemniscate.height_m)) {
        refuse("lemniscate: width_m and height_m must be finite");
      }
      lemniscate_ = c.lemniscate;
      period_s_ = c.lemniscate.period_s;
      break;
    default:
      check_fourier(c.joint_fourier);
      fourier_ = c.joint_fourier;
      period_s_ = 1.0 / c.joint_fourier.base_hz;
      break;
  }
  return period_s_;
}

double Trajectory::build_waypoints(const WaypointsParams& p) {
  if (p.points_m.size() < 2) {
    refuse("waypoints: " + std::to_string(p.points_m.size()) + " points, at least 2 needed");
  }
  for (std::size_t i = 0; i < p.points_m.size(); ++i) {
    require_finite(p.points_m[i], "waypoints: point " + std::to_string(i + 1));
  }
  std::vector<PolySegment> segments;
  if (p.mode == WaypointMode::kSpline) {
    require_positive(p.speed_mps, "waypoints: speed_mps");
    segments = cubic_spline_segments(chord_times_s(p.points_m, p.speed_mps), p.points_m,
                                     SplineEnds::kClampedAtRest);
  } else {
    require_positive(p.max_speed_mps, "waypoints: max_speed_mps");
    require_positive(p.max_accel_mps2, "waypoints: max_accel_mps2");
    if (!(std::isfinite(p.dwell_s) && p.dwell_s >= 0.0)) {
      refuse("waypoints: dwell_s must be >= 0 and finite");
    }
    segments = minimum_jerk_segments(p.points_m, p.max_speed_mps, p.max_accel_mps2, p.dwell_s);
  }
  pieces_ = PiecewisePoly(std::move(segments), p.points_m.back(), 0);
  return pieces_.end_s();
}

double Trajectory::build_file(const FileTrajectoryParams& p) {
  const std::vector<TrajectorySample>& rows = p.samples;
  if (rows.size() < 2) {
    refuse("trajectory file: " + std::to_string(rows.size()) + " samples, at least 2 needed");
  }
  std::vector<double> t_s(rows.size());
  std::vector<Vec2> y(rows.size()), ydot(rows.size()), yddot(rows.size());
  bool derivatives = true;  // on every row: quintic Hermite; else the spline through y
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const std::string row = "trajectory file: sample " + std::to_string(i + 1);
    if (!std::isfinite(rows[i].t_s)) refuse(row + ": the time is not finite");
    if (i > 0 && !(rows[i].t_s > rows[i - 1].t_s)) {
      refuse(row + ": the time is not after the previous sample's (times must increase)");
    }
    require_finite(rows[i].y, row + ": y");
    t_s[i] = rows[i].t_s - rows.front().t_s;  // the trajectory starts at the first sample
    y[i] = rows[i].y;
    ydot[i] = rows[i].ydot;
    yddot[i] = rows[i].yddot;
    derivatives = derivatives && ydot[i].allFinite() && yddot[i].allFinite();
  }
  if (!derivatives && rows.size() < 4) {
    refuse("trajectory file: " + std::to_string(rows.size()) +
           " samples without derivatives, at least 4 needed (the not-a-knot spline)");
  }
  std::vector<PolySegment> segments = derivatives
                                          ? quintic_hermite_segments(t_s, y, ydot, yddot)
                                          : cubic_spline_segments(t_s, y, SplineEnds::kNotAKnot);
  for (std::size_t i = 0; i < segments.size(); ++i) segments[i].file_row = static_cast<int>(i) + 1;
  pieces_ = PiecewisePoly(std::move(segments), y.back(), static_cast<int>(rows.size()));
  return pieces_.end_s();
}

// x = c_x + (w/2) sin(a t), y = c_y + (h/2) sin(2 a t), a = 2 pi / P [rad/s].
CartesianReference Trajectory::lemniscate_at(double t_s) const noexcept {
  const LemniscateParams& p = lemniscate_;
  const double a = 2.0 * M_PI / p.period_s;
  const double half_w = 0.5 * p.width_m, half_h = 0.5 * p.height_m;
  const double s1 = std::sin(a * t_s), c1 = std::cos(a * t_s);
  const double s2 = std::sin(2.0 * a * t_s), c2 = std::cos(2.0 * a * t_s);
  CartesianReference r;
  r.y = p.centre_m + Vec2(half_w * s1, half_h * s2);
  r.ydot = Vec2(half_w * a * c1, 2.0 * half_h * a * c2);
  r.yddot = Vec2(-half_w * a * a * s1, -4.0 * half_h * a * a * s2);
  return r;
}

// q_j = offset_j + sum_k (S_jk sin(k w t) + C_jk cos(k w t)), k = 1..N, w = 2 pi base_hz;
// y = h(q), ydot = J qdot, yddot = J qddot + Jdot(q, qdot) qdot (the chain rule on h).
CartesianReference Trajectory::joint_fourier_at(double t_s) const noexcept {
  const double w = 2.0 * M_PI * fourier_.base_hz;  // [rad/s]
  Vec2 q = fourier_.offset_rad, qdot = Vec2::Zero(), qddot = Vec2::Zero();
  for (int j = 0; j < 2; ++j) {
    const std::vector<double>& S = fourier_.sin_rad[j];
    const std::vector<double>& C = fourier_.cos_rad[j];
    const std::size_t harmonics = std::max(S.size(), C.size());
    for (std::size_t k = 0; k < harmonics; ++k) {
      const double wk = static_cast<double>(k + 1) * w;
      const double s = std::sin(wk * t_s), c = std::cos(wk * t_s);
      const double a = k < S.size() ? S[k] : 0.0, b = k < C.size() ? C[k] : 0.0;
      q(j) += a * s + b * c;
      qdot(j) += wk * (a * c - b * s);
      qddot(j) -= wk * wk * (a * s + b * c);
    }
  }
  CartesianReference r;
  r.y = kin_.forward(q);
  const Mat2 J = kin_.jacobian(q);
  r.ydot = J * qdot;
  r.yddot = J * qddot + kin_.jacobian_dot(q, qdot) * qdot;
  return r;
}

}  // namespace armctl
