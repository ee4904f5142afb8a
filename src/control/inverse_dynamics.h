// The paper's baseline, joint-space inverse dynamics (55) with the Euler velocity (56):
//   u = M(q) [qddot_d + Kv' (qdot_d - qdot) + Kp' (q_d - q)] + C(q, qdot) qdot + Fv qdot
//       + f_cl(qdot),    qdot(kT) = (q(kT) - q((k-1)T)) / T
// with q_d, qdot_d, qddot_d from the inverse kinematics (50)-(52) of the Cartesian reference
// (for the circle (49), as the paper does; any trajectory likewise, elbow branch q2 in [0, pi]).
//
// Holding (ControlInput::holding) differs in two terms, so that the arm reaches the hold's
// in-position window (runtime/hold_window.h) and comes to rest in it; Running and the stop are
// the paper's (55)-(56) unchanged.
// - Coulomb friction, f_cl (47), is evaluated at the velocity (55) approaches the point with,
//   qdot_d + Kp'/Kv' (q_d - q), not at the estimated velocity. At rest the Euler difference is
//   0, so (55) gave no friction compensation, and the stiffness M Kp' alone (0.005 V a count on
//   joint 2, 0.016 V on joint 1 at q2 = 90 deg) stopped against theta_9..12 (0.055 V) up to
//   11 counts off the point: the arm rested outside the window and limit-cycled there under
//   full control. The approach velocity breaks the arm loose towards the point at any error;
//   it is the velocity the arm moves with, so the model's friction cancels the plant's, and it
//   vanishes at the point. (The synthetic-velocity law (57) does the same with omega_d (17).)
// - The velocity in the Kv' and C, Fv terms is the Euler difference low-passed
//   (kHoldVelocityTau_s in the .cpp): each count flip gave a spike of 3 V through M Kv'.
// No integral of the error instead: above Kp' Kv' (2000 1/s^3) the loop is unstable, below it
// the integral builds the 0.055 V slowly at one count, and it winds up over the arrival (the
// stop ends with the arm some 2.4 mm behind its reference). A push leaves the window and meets
// the full stiffness M Kp', M Kv' of (55).
#pragma once

#include "control/controller.h"
#include "model/dynamics.h"

namespace armctl {

struct InverseDynamicsGains {
  Vec2 kp{100.0, 100.0};  // Kp' [1/s^2]
  Vec2 kv{20.0, 20.0};    // Kv' [1/s]  (critically damped with Kp': 20 = 2 sqrt(100))
};

class InverseDynamicsController {
 public:
  InverseDynamicsController(const RigParams& model, const InverseDynamicsGains& gains,
                            double period_s) noexcept;

  // Starts the Euler difference at rest: q[-1] = q[0].
  void reset(const ControlInput& in) noexcept;
  void step(const ControlInput& in, ControlOutput& out) noexcept;
  void set_gains(const InverseDynamicsGains& gains) noexcept { gains_ = gains; }
  [[nodiscard]] const InverseDynamicsGains& gains() const noexcept { return gains_; }

 private:
  Kinematics kin_;
  Dynamics dyn_;
  InverseDynamicsGains gains_;
  double period_s_;
  // Holding's (55), see above.
  [[nodiscard]] Vec2 hold_feedback(const ControlInput& in, const JointReference& jr) const noexcept;

  Vec2 q_prev_ = Vec2::Zero();
  Vec2 qdot_hold_ = Vec2::Zero();  // the Euler difference (56), low-passed [rad/s]
};

}  // namespace armctl
