#include "control/inverse_dynamics.h"

namespace armctl {

InverseDynamicsController::InverseDynamicsController(const RigParams& model,
                                                     const InverseDynamicsGains& gains,
                                                     double period_s) noexcept
    : kin_(model), dyn_(model.theta), gains_(gains), period_s_(period_s) {}

void InverseDynamicsController::reset(const ControlInput& in) noexcept { q_prev_ = in.q; }

void InverseDynamicsController::step(const ControlInput& in, ControlOutput& out) noexcept {
  const CartesianReference& ref = in.ref;
  out.y = kin_.forward(in.q);
  out.yd = ref.y;
  out.det_j = kin_.jacobian_det(in.q);
  const Vec2 qdot = in.has_exact_qdot ? in.exact_qdot : Vec2((in.q - q_prev_) / period_s_);  // (56)
  q_prev_ = in.q;
  JointReference jr;
  if (!joint_reference(kin_, ref.y, ref.ydot, ref.yddot, jr)) {  // (50)-(52)
    out.ok = false;
    out.u.setZero();
    return;
  }
  const Vec2 q_err = jr.q - in.q;
  const Vec2 qdot_err = jr.qdot - qdot;
  if (in.in_position) {
    // (55) without its feedback: the model's torque for the reference's own motion.
    out.u = dyn_.inertia(in.q) * jr.qddot + dyn_.nonlinear_terms(in.q, jr.qdot);
  } else {
    const Vec2 accel = jr.qddot + gains_.kv.cwiseProduct(qdot_err) + gains_.kp.cwiseProduct(q_err);
    out.u = dyn_.inertia(in.q) * accel + dyn_.nonlinear_terms(in.q, qdot);  // (55)
  }
  out.qd = jr.q;
  out.qdot_est = qdot;
  out.omega_d.setZero();
  out.theta.setZero();
  out.xi.setZero();
  out.ok = out.u.allFinite();
}

}  // namespace armctl
