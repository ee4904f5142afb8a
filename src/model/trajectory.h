// The desired circle (49): y_d(t) = y_c + r0 [sin(v0 t / r0), cos(v0 t / r0)]  [m]
// traced clockwise at constant tangential speed v0 [m/s], starting at the top of the circle.
#pragma once

#include "model/kinematics.h"

namespace armctl {

struct CircleParams {
  Vec2 centre_m{0.1061, 0.1061};  // [m] (49); the same point as (0.15, 0) rotated by 45 degrees
  double radius_m = 0.05;         // r0 [m]
  double speed_mps = 0.30;        // v0 [m/s]
};

struct CartesianReference {
  Vec2 y;      // [m]
  Vec2 ydot;   // [m/s]
  Vec2 yddot;  // [m/s^2]
};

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

}  // namespace armctl
