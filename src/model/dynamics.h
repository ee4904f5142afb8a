// The experimental arm's model in volt units, (43)-(48):
//   M(q) qddot + C(q, qdot) qdot + Fv qdot + f_cl(qdot) + g(q) = u,   g = 0 (horizontal arm)
// M-bar is not symmetric (each row is scaled by its own motor constant, docs/paper-notes.md item
// 4), so it is inverted with a general 2x2 inverse, never a Cholesky factorisation.
#pragma once

#include <Eigen/Core>

#include "model/kinematics.h"
#include "model/rig_params.h"

namespace armctl {

class Dynamics {
 public:
  explicit Dynamics(const ThetaVector& theta) noexcept : th_(theta) {}

  [[nodiscard]] Mat2 inertia(const Vec2& q) const noexcept;                     // M-bar (44)
  [[nodiscard]] Mat2 coriolis(const Vec2& q, const Vec2& qdot) const noexcept;  // C-bar (45)
  [[nodiscard]] Mat2 viscous() const noexcept;                                  // Fv-bar (46)
  [[nodiscard]] Vec2 coulomb(const Vec2& qdot) const noexcept;                  // f_cl (47)

  // Everything but the inertial term: C(q, w) w + Fv w + f_cl(w)  [V]
  [[nodiscard]] Vec2 nonlinear_terms(const Vec2& q, const Vec2& w) const noexcept;

  // Forward dynamics: qddot = M(q)^-1 (u - C qdot - Fv qdot - f_cl(qdot))  [rad/s^2]
  [[nodiscard]] Vec2 acceleration(const Vec2& q, const Vec2& qdot, const Vec2& u) const noexcept;

  [[nodiscard]] const ThetaVector& theta() const noexcept { return th_; }

 private:
  ThetaVector th_;
};

}  // namespace armctl
