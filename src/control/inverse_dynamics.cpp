#include "control/inverse_dynamics.h"

namespace armctl {

namespace {
// Holding's velocity estimate: the Euler difference (56) through a first-order low-pass of this
// time constant [s]. A count flip, one count per period (3.1 rad/s at 2000 counts/rev), becomes
// a tenth of that (0.3 V through M Kv' instead of 3 V), and 10 ms adds 6 degrees of lag at the
// loop's 10 rad/s (Kp' = 100); 20 ms answered a push more slowly.
constexpr double kHoldVelocityTau_s = 0.01;
}  // namespace

InverseDynamicsController::InverseDynamicsController(const RigParams& model,
                                                     const InverseDynamicsGains& gains,
                                                     double period_s) noexcept
    : kin_(model), dyn_(model.theta), gains_(gains), period_s_(period_s) {}

void InverseDynamicsController::reset(const ControlInput& in) noexcept {
  q_prev_ = in.q;
  qdot_hold_.setZero();
}

void InverseDynamicsController::step(const ControlInput& in, ControlOutput& out) noexcept {
  const CartesianReference& ref = in.ref;
  out.y = kin_.forward(in.q);
  out.yd = ref.y;
  out.det_j = kin_.jacobian_det(in.q);
  const Vec2 qdot = in.has_exact_qdot ? in.exact_qdot : Vec2((in.q - q_prev_) / period_s_);  // (56)
  q_prev_ = in.q;
  // Filtered in every state, so that it has followed the stop when Holding begins.
  qdot_hold_ += period_s_ / (kHoldVelocityTau_s + period_s_) * (qdot - qdot_hold_);
  JointReference jr;
  if (!joint_reference(kin_, ref.y, ref.ydot, ref.yddot, jr)) {  // (50)-(52)
    out.ok = false;
    out.u.setZero();
    return;
  }
  const Vec2 q_err = jr.q - in.q;
  const Vec2 qdot_err = jr.qdot - qdot;
  if (in.holding) {
    out.u = hold_feedback(in, jr);
  } else if (in.in_position) {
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

Vec2 InverseDynamicsController::hold_feedback(const ControlInput& in,
                                              const JointReference& jr) const noexcept {
  const Mat2 m = dyn_.inertia(in.q);
  if (in.in_position) return m * jr.qddot + dyn_.nonlinear_terms(in.q, jr.qdot);
  const Vec2 q_err = jr.q - in.q;
  const Vec2& w = qdot_hold_;
  // The velocity at which (55) approaches the point: Kp'/Kv' e (half the loop's 10 rad/s).
  const Vec2 w_approach = jr.qdot + gains_.kp.cwiseQuotient(gains_.kv).cwiseProduct(q_err);
  const Vec2 accel = jr.qddot + gains_.kv.cwiseProduct(jr.qdot - w) + gains_.kp.cwiseProduct(q_err);
  return m * accel + dyn_.coriolis(in.q, w) * w + dyn_.viscous() * w + dyn_.coulomb(w_approach);
}

}  // namespace armctl
