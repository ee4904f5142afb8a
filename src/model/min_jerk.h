// A minimum-jerk move in operational space between two states, for the approach to a
// trajectory's start: per axis the quintic x(t) = sum_n c_n t^n, 0 <= t <= T, with position,
// velocity and acceleration given at both ends (six conditions, six coefficients). From rest
// to rest it is the classic 10 s^3 - 15 s^4 + 6 s^5 profile (peak speed 15/8 D/T, peak
// acceleration 10/sqrt(3) D/T^2); arriving with a velocity it blends into the motion it joins.
#pragma once

#include <array>

#include "model/trajectory.h"

namespace armctl {

class MinJerkMove {
 public:
  MinJerkMove() noexcept = default;
  // The move from `from` to `to` over duration_s > 0 [s].
  MinJerkMove(const CartesianReference& from, const CartesianReference& to,
              double duration_s) noexcept;

  // The shortest move, on a grid of durations growing by 5 %, whose sampled peak speed and
  // acceleration stay within the limits [m/s, m/s^2]; limits below the end state's own speed
  // or acceleration are raised to 1.05 of it (the move must arrive with them). An end state at
  // rest whose acceleration makes that impossible (a clamped spline's start) is approached at
  // rest with no acceleration: the trajectory's own first step then follows. false if no
  // duration up to max_duration_s meets them. Bounded work: no allocation, at most 200
  // candidates of 128 samples each.
  [[nodiscard]] static bool plan(const CartesianReference& from, const CartesianReference& to,
                                 double max_speed_mps, double max_accel_mps2, double max_duration_s,
                                 MinJerkMove& out) noexcept;

  // The reference at t [s] from the move's start; after its end, the end state's position
  // moved on with its velocity and acceleration (callers switch to what follows at T).
  [[nodiscard]] CartesianReference at(double t_s) const noexcept;
  [[nodiscard]] double duration_s() const noexcept { return duration_s_; }

 private:
  std::array<Vec2, 6> c_{};  // [m / s^n]
  double duration_s_ = 0.0;
};

}  // namespace armctl
