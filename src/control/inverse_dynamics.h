// The paper's baseline, joint-space inverse dynamics (55) with the Euler velocity (56):
//   u = M(q) [qddot_d + Kv' (qdot_d - qdot) + Kp' (q_d - q)] + C(q, qdot) qdot + Fv qdot
//       + f_cl(qdot),    qdot(kT) = (q(kT) - q((k-1)T)) / T
// with q_d, qdot_d, qddot_d from the inverse kinematics (50)-(52) of the Cartesian reference
// (for the circle (49), as the paper does; any trajectory likewise, elbow branch q2 in [0, pi]).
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
  Vec2 q_prev_ = Vec2::Zero();
};

}  // namespace armctl
