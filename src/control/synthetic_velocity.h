// The paper's controller: primary loop (57)-(58), filter (15)-(16), secondary loop (17)-(18).
//
//   secondary:  v = ydot_d + Ko tanh(y_d - h(q)),  omega_d = J(q)^-1 v                    (17)
//               omegadot_d* = -J^-1 Jdot(q, omega_d) J^-1 v + J^-1 yddot_d                 (18)
//   filter:     xdot = -theta,  theta = omega_d + A x + A q                         (15)-(16)
//   primary:    u = M(q) omegadot_d* + C(q, omega_d) omega_d + Fv omega_d + f_cl(omega_d)
//                   + Kp' xidot + Ki' xi,   xidot = omega_d - theta                  (57)-(58)
//
// Discretised with forward Euler at the sample period T: x[k+1] = x[k] - T theta[k] and
// xi[k+1] = xi[k] + T xidot[k]. Forward Euler keeps theta an unbiased estimate of qdot (for a
// ramp q = v t it converges to v exactly); a ZOH-exact filter would have a gain
// aT / (1 - exp(-aT)) = 1.27 at a = 500 1/s (docs/paper-notes.md, "Discrete time"). Stable for 0 <
// a T < 2.
#pragma once

#include "control/controller.h"
#include "model/dynamics.h"

namespace armctl {

struct SyntheticVelocityGains {
  Vec2 kp{0.8, 0.8};     // Kp' [V s/rad]
  Vec2 ki{8.0, 8.0};     // Ki' [V/rad]
  Vec2 a{500.0, 500.0};  // A [1/s]
  Vec2 ko{8.0, 6.0};     // Ko [1/s]
};

class SyntheticVelocityController {
 public:
  SyntheticVelocityController(const RigParams& model, const SyntheticVelocityGains& gains,
                              double period_s) noexcept;

  // Initialises x so that theta(0) = 0: x(0) = -q(0) - A^-1 omega_d(0, q(0)) (docs/paper-notes.md
  // item 5), and xi(0) = 0.
  void reset(const ControlInput& in) noexcept;
  void step(const ControlInput& in, ControlOutput& out) noexcept;

  // Bumpless gain change, taken at the start of the next step() with that step's q: Ki' xi
  // and theta stay continuous, i.e. xi' = Ki xi / Ki' and x' = A (x + q) / A' - q.
  void set_gains(const SyntheticVelocityGains& gains) noexcept {
    pending_gains_ = gains;
    has_pending_gains_ = true;
  }
  // The gains in force (a pending set_gains() shows from the next step on).
  [[nodiscard]] const SyntheticVelocityGains& gains() const noexcept { return gains_; }

  [[nodiscard]] const Vec2& filter_state() const noexcept { return x_; }
  [[nodiscard]] const Vec2& integrator_state() const noexcept { return xi_; }

 private:
  // omega_d (17) and omegadot_d* (18) for the reference and position q with the gain ko (Ko, or
  // zero for the reference's own motion); false if J is singular.
  bool secondary_loop(const CartesianReference& ref, const Vec2& q, const Vec2& ko, Vec2& y,
                      Vec2& omega_d, Vec2& omegadot_d) const noexcept;
  // (57) without its feedback terms: the model's torque for the reference's motion [V].
  [[nodiscard]] Vec2 feedforward(const CartesianReference& ref, const Vec2& q) const noexcept;

  Kinematics kin_;
  Dynamics dyn_;
  SyntheticVelocityGains gains_;
  double period_s_;
  Vec2 x_ = Vec2::Zero();   // filter state (15) [rad]
  Vec2 xi_ = Vec2::Zero();  // integrator (58) [rad]
  SyntheticVelocityGains pending_gains_;
  bool has_pending_gains_ = false;
};

}  // namespace armctl
