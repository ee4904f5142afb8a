// Piecewise polynomials in time: the waypoints kind (minimum-jerk segments, the clamped spline)
// and the file kind (quintic Hermite segments, the not-a-knot spline). Built off the loop (the
// builders allocate and throw std::invalid_argument); evaluated noexcept and allocation-free.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "model/kinematics.h"

namespace armctl {

struct CartesianReference;  // model/trajectory.h

// Segment i covers [t0, t1) with y(t) = sum_n c[n] (t - t0)^n.
struct PolySegment {
  double t0_s = 0.0, t1_s = 0.0;  // [s]
  // [m / s^n]; each zeroed explicitly: Eigen's default constructor leaves a Vec2 uninitialised.
  std::array<Vec2, 6> c{Vec2::Zero(), Vec2::Zero(), Vec2::Zero(),
                        Vec2::Zero(), Vec2::Zero(), Vec2::Zero()};
  int file_row = 0;  // the file kind's sample (1-based) at t0, 0 for the others
};

class PiecewisePoly {
 public:
  PiecewisePoly() = default;
  // segments: contiguous from t = 0 (each t0 the previous t1). Before 0 the start is held at
  // rest, from the last t1 on rest_end (with row end_row); no segments: rest_end throughout.
  PiecewisePoly(std::vector<PolySegment> segments, const Vec2& rest_end, int end_row);

  [[nodiscard]] CartesianReference at(double t_s) const noexcept;
  [[nodiscard]] int row_at(double t_s) const noexcept;
  [[nodiscard]] double end_s() const noexcept { return segments_.empty() ? 0.0 : end_s_; }
  [[nodiscard]] const std::vector<PolySegment>& segments() const noexcept { return segments_; }

 private:
  // The segment holding t, which must be in [0, end_s()).
  [[nodiscard]] const PolySegment& segment_at(double t_s) const noexcept;

  std::vector<PolySegment> segments_;
  Vec2 rest_start_ = Vec2::Zero();
  Vec2 rest_end_ = Vec2::Zero();
  double end_s_ = 0.0;
  int start_row_ = 0;
  int end_row_ = 0;
};

// Rest-to-rest straight segments p_i -> p_i+1 with s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5,
// tau = t / T, each T the smallest with peak speed 15/8 D/T <= max_speed and peak acceleration
// 10/sqrt(3) D/T^2 <= max_accel (D = |p_i+1 - p_i|); a rest of dwell_s at each point but the
// last, before leaving it. A zero-length segment (a repeated point) is only its dwell.
[[nodiscard]] std::vector<PolySegment> minimum_jerk_segments(const std::vector<Vec2>& points,
                                                             double max_speed_mps,
                                                             double max_accel_mps2, double dwell_s);
// The smallest duration [s] of a minimum-jerk segment of length distance_m under both limits.
[[nodiscard]] double minimum_jerk_duration_s(double distance_m, double max_speed_mps,
                                             double max_accel_mps2) noexcept;

enum class SplineEnds : std::uint8_t {
  kClampedAtRest,  // ydot = 0 at both ends (the waypoints spline: starts and stops at rest)
  kNotAKnot,       // the third derivative continuous at the second and last-but-one knots
};
// The C2 cubic spline through (t_i, y_i), t strictly increasing; clamped: at least 2 knots,
// not-a-knot: at least 4.
[[nodiscard]] std::vector<PolySegment> cubic_spline_segments(const std::vector<double>& t_s,
                                                             const std::vector<Vec2>& y,
                                                             SplineEnds ends);
// Quintic Hermite segments matching y, ydot, yddot at both ends of every interval (C2 by
// construction); at least 2 knots, t strictly increasing.
[[nodiscard]] std::vector<PolySegment> quintic_hermite_segments(const std::vector<double>& t_s,
                                                                const std::vector<Vec2>& y,
                                                                const std::vector<Vec2>& ydot,
                                                                const std::vector<Vec2>& yddot);

}  // namespace armctl
