// The desired motion of the tip in operational space: y_d(t), ydot_d(t), yddot_d(t).
//
//   circle (49):    y_d(t) = y_c + r0 [sin(v0 t / r0), cos(v0 t / r0)]  [m], clockwise at constant
//                   tangential speed v0 [m/s], starting at the top of the circle (the paper's).
//   lemniscate:     a figure-eight (Lissajous 1:2) about a centre, of a width, height and period.
//   waypoints:      Cartesian points joined by rest-to-rest minimum-jerk (quintic) segments under
//                   speed and acceleration limits, or by a C2 cubic spline at a given speed;
//                   optional dwell at each point.
//   file:           samples t, x, y (optionally the derivatives) from a CSV, interpolated by a C2
//                   cubic spline where the derivatives are not given.
//   joint_fourier:  a finite Fourier series per joint, q_d(t), tracked in operational space
//                   through y_d = h(q_d): the excitation for identification.
//
// Piecewise kinds in detail: the minimum-jerk waypoints rest dwell_s at each point but the last
// before leaving it; the waypoints spline is clamped (ydot = 0 at both ends) with knot times
// from the cumulative chord length / speed_mps, consecutive points distinct, dwell ignored. A
// file with ydot and yddot on every row is joined by quintic Hermite segments (y, ydot, yddot
// matched at every sample), otherwise by the not-a-knot C2 cubic spline through y (at least 4
// samples; exact for cubics, O(h^4) at the ends too, unlike the natural spline's yddot = 0).
// Time 0 is the first sample's t; after the last sample the file holds its last point at rest.
//
// A Trajectory is built off the loop (it may allocate); everything it offers after that is
// noexcept and allocation-free, for the loop to call every tick.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "model/kinematics.h"
#include "model/piecewise.h"
#include "model/polyline.h"
#include "model/rig_params.h"

namespace armctl {

struct CircleParams {
  Vec2 centre_m{0.1061, 0.1061};  // [m] (49); the same point as (0.15, 0) rotated by 45 degrees
  double radius_m = 0.05;         // r0 [m]
  double speed_mps = 0.30;        // v0 [m/s]
};

struct CartesianReference {
  Vec2 y = Vec2::Zero();      // [m]
  Vec2 ydot = Vec2::Zero();   // [m/s]
  Vec2 yddot = Vec2::Zero();  // [m/s^2]
};

// The paper's circle (49), its arithmetic fixed: the paper's figures depend on it to the last
// digit.
class CircleTrajectory {
 public:
  explicit CircleTrajectory(const CircleParams& p) noexcept : p_(p) {}
  [[nodiscard]] CartesianReference at(double t_s) const noexcept;
  // Contouring error e_C = r0 - |y - y_c| [m] (Section 4.5), about the centre of the circle
  // actually tracked (docs/paper-notes.md item 3: the text names a different centre).
  [[nodiscard]] double contouring_error(const Vec2& y) const noexcept;
  [[nodiscard]] const CircleParams& params() const noexcept { return p_; }

 private:
  CircleParams p_;
};

enum class TrajectoryKind : std::uint8_t { kCircle, kLemniscate, kWaypoints, kFile, kJointFourier };
// The kind's word in trajectory.kind (the config room's table is built from these).
[[nodiscard]] constexpr const char* to_string(TrajectoryKind k) noexcept {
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

// x = c_x + (w/2) sin(2 pi t / P),  y = c_y + (h/2) sin(4 pi t / P): starts at the centre.
struct LemniscateParams {
  Vec2 centre_m{0.1061, 0.1061};  // [m]
  double width_m = 0.08;          // [m] extent along x
  double height_m = 0.04;         // [m] extent along y
  double period_s = 4.0;          // [s] one figure-eight
  bool operator==(const LemniscateParams&) const = default;
};

enum class WaypointMode : std::uint8_t { kMinimumJerk, kSpline };

struct WaypointsParams {
  std::vector<Vec2> points_m;  // [m], at least 2
  WaypointMode mode = WaypointMode::kMinimumJerk;
  double max_speed_mps = 0.10;   // minimum-jerk: the peak speed of each segment [m/s]
  double max_accel_mps2 = 0.50;  // minimum-jerk: the peak acceleration of each segment [m/s^2]
  double speed_mps = 0.10;       // spline: the mean speed along the chords [m/s]
  double dwell_s = 0.0;          // rest at each point after arriving (not after the last) [s]
  bool operator==(const WaypointsParams&) const = default;
};

// One row of a trajectory file; the derivatives are NaN where the file does not give them.
struct TrajectorySample {
  double t_s = 0.0;
  Vec2 y = Vec2::Zero();  // [m]
  Vec2 ydot{std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  Vec2 yddot{std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  bool operator==(const TrajectorySample& o) const {
    auto same = [](const Vec2& a, const Vec2& b) {
      for (int i = 0; i < 2; ++i)
        if (!(a(i) == b(i) || (a(i) != a(i) && b(i) != b(i)))) return false;
      return true;
    };
    return t_s == o.t_s && same(y, o.y) && same(ydot, o.ydot) && same(yddot, o.yddot);
  }
};

struct FileTrajectoryParams {
  std::string path;                       // the CSV as named in the config ("" until given)
  std::vector<TrajectorySample> samples;  // its rows, read by the config room
  std::vector<int> lines;                 // the file's line of each sample (1-based)
  bool operator==(const FileTrajectoryParams&) const = default;
};

// q_j(t) = offset_j + sum_{k=1..N} (sin_j[k-1] sin(k w t) + cos_j[k-1] cos(k w t)),
// w = 2 pi base_hz; angles in degrees in the file, radians here.
struct JointFourierParams {
  double base_hz = 0.1;                          // [Hz]
  Vec2 offset_rad{0.0, 1.5707963267948966};      // [rad]
  std::array<std::vector<double>, 2> sin_rad{};  // [rad], one coefficient per harmonic
  std::array<std::vector<double>, 2> cos_rad{};  // [rad]
  bool operator==(const JointFourierParams&) const = default;
};

// The trajectory section of the configuration. The circle's keys sit at the section's top level
// (the paper's configurations predate the other kinds); the other kinds have their own
// sub-sections, read only when selected.
struct TrajectoryConfig {
  TrajectoryKind kind = TrajectoryKind::kCircle;
  Vec2 centre_m{0.1061, 0.1061};  // circle [m]
  double radius_m = 0.05;         // circle [m]
  double speed_mps = 0.30;        // circle [m/s]
  int laps = 0;                   // periodic kinds: periods to run, 0: endless
  double duration_s = 0.0;        // a finite run of this length [s], 0: the kind's own
  LemniscateParams lemniscate;
  WaypointsParams waypoints;
  FileTrajectoryParams file;
  JointFourierParams joint_fourier;

  [[nodiscard]] CircleParams circle() const noexcept { return {centre_m, radius_m, speed_mps}; }
};

class Trajectory {
 public:
  // Off the loop: precomputes segments, spline coefficients and the sampled path. The config is
  // assumed read and checked (config room); a kind's own impossibilities (fewer than two
  // points, a non-increasing time) throw std::invalid_argument naming them.
  Trajectory(const TrajectoryConfig& c, const RigParams& model);

  // The reference at t [s] from the trajectory's start. Periodic kinds repeat for every t >= 0
  // (laps and duration_s end a run, not the function: a controlled stop continues along the
  // path); finite kinds hold their last point, at rest, after their end.
  [[nodiscard]] CartesianReference at(double t_s) const noexcept;
  // The run's length [s]: laps * period, duration_s, or a finite kind's own; +inf if endless.
  [[nodiscard]] double duration_s() const noexcept { return duration_s_; }
  // The period [s] of a periodic kind, 0 for a finite one.
  [[nodiscard]] double period_s() const noexcept { return period_s_; }
  [[nodiscard]] TrajectoryKind kind() const noexcept { return kind_; }

  // The contouring error [m]: for the circle the paper's signed r0 - |y - y_c| (Section 4.5),
  // for every other path the distance from y to the closest point of the densely sampled path.
  [[nodiscard]] double contouring_error(const Vec2& y) const noexcept;
  // The path's geometry: one period, or the whole of a finite path, as a polyline [m].
  [[nodiscard]] const std::vector<Vec2>& path() const noexcept { return path_polyline_.points(); }
  // For the file kind: the row (1-based) of the sample at or before t among the file's samples
  // (before 0: 1; from the end on: the last), so that a refusal can name it; 0 for the other
  // kinds. The samples carry no line numbers (comments, blank lines and a header shift them):
  // the file's line of row r is parse_trajectory_csv's sample_lines[r - 1] (config room).
  [[nodiscard]] int file_row_at(double t_s) const noexcept;

 private:
  // The kinds' parts of the constructor: each sets what it owns (segments, period) and returns
  // its own length [s] (a periodic kind: its period).
  double build_periodic(const TrajectoryConfig& c);
  double build_waypoints(const WaypointsParams& p);
  double build_file(const FileTrajectoryParams& p);
  void set_duration(const TrajectoryConfig& c, double own_length_s) noexcept;
  // The sampled path: N = kPeriodicPathPoints over one period (closed), or one point per
  // kFinitePathStep_s over a finite path, at most kFinitePathMaxPoints, both ends included.
  void sample_path(double own_length_s);
  [[nodiscard]] CartesianReference lemniscate_at(double t_s) const noexcept;
  [[nodiscard]] CartesianReference joint_fourier_at(double t_s) const noexcept;

  TrajectoryKind kind_;
  CircleTrajectory circle_;
  double duration_s_ = std::numeric_limits<double>::infinity();
  double period_s_ = 0.0;
  Polyline path_polyline_;
  // The waypoints and file kinds: piecewise polynomials in time (model/piecewise.h), each
  // segment with its file row.
  PiecewisePoly pieces_;
  LemniscateParams lemniscate_;
  JointFourierParams fourier_;
  Kinematics kin_;
};

}  // namespace armctl
