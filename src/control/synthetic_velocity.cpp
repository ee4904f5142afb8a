#include "control/synthetic_velocity.h"

#include <Eigen/LU>
#include <cmath>

namespace armctl {

namespace {
// Below this |det J| [m^2] the inverse is not trusted; the safety layer has its own, larger floor.
constexpr double kSingularDet = 1e-12;
}  // namespace

SyntheticVelocityController::SyntheticVelocityController(const RigParams& model,
                                                         const SyntheticVelocityGains& gains,
                                                         double period_s) noexcept
    : kin_(model), dyn_(model.theta), gains_(gains), period_s_(period_s) {}

bool SyntheticVelocityController::secondary_loop(const CartesianReference& ref, const Vec2& q,
                                                 const Vec2& ko, Vec2& y, Vec2& omega_d,
                                                 Vec2& omegadot_d) const noexcept {
  y = kin_.forward(q);
  const Mat2 j = kin_.jacobian(q);
  if (std::abs(j.determinant()) < kSingularDet) return false;
  const Mat2 j_inv = j.inverse();
  const Vec2 y_err = ref.y - y;
  const Vec2 v = ref.ydot + ko.cwiseProduct(y_err.array().tanh().matrix());  // (17)
  omega_d = j_inv * v;
  // (18): d/dt(J^-1) along omega_d is -J^-1 Jdot(q, omega_d) J^-1, and J^-1 v = omega_d.
  omegadot_d = -j_inv * (kin_.jacobian_dot(q, omega_d) * omega_d) + j_inv * ref.yddot;
  return true;
}

void SyntheticVelocityController::reset(const ControlInput& in) noexcept {
  Vec2 y, omega_d, omegadot_d;
  if (has_pending_gains_) {
    gains_ = pending_gains_;
    has_pending_gains_ = false;
  }
  xi_.setZero();
  if (!secondary_loop(in.ref, in.q, gains_.ko, y, omega_d, omegadot_d)) {
    omega_d.setZero();
  }
  x_ = -in.q - omega_d.cwiseQuotient(gains_.a);
}

void SyntheticVelocityController::step(const ControlInput& in, ControlOutput& out) noexcept {
  if (has_pending_gains_) {
    // Bumpless: rescale the states so that Ki' xi and A (x + q) are what they were.
    xi_ = gains_.ki.cwiseProduct(xi_).cwiseQuotient(pending_gains_.ki);
    x_ = gains_.a.cwiseProduct(x_ + in.q).cwiseQuotient(pending_gains_.a) - in.q;
    gains_ = pending_gains_;
    has_pending_gains_ = false;
  }
  Vec2 omega_d, omegadot_d;
  out.ok = secondary_loop(in.ref, in.q, gains_.ko, out.y, omega_d, omegadot_d);
  out.yd = in.ref.y;
  out.det_j = kin_.jacobian_det(in.q);
  if (!out.ok) {
    out.u.setZero();
    return;
  }
  const Vec2 theta = omega_d + gains_.a.cwiseProduct(x_ + in.q);  // (16)
  const Vec2 xi_dot = omega_d - theta;                            // (58)
  if (in.in_position) {
    out.u = feedforward(in.ref, in.q);
  } else {
    out.u = dyn_.inertia(in.q) * omegadot_d + dyn_.nonlinear_terms(in.q, omega_d) +
            gains_.kp.cwiseProduct(xi_dot) + gains_.ki.cwiseProduct(xi_);  // (57)
  }
  out.omega_d = omega_d;
  out.theta = theta;
  out.xi = xi_;
  out.qd.setZero();
  out.qdot_est.setZero();
  out.ok = out.u.allFinite();
  // Forward Euler updates for the next sample (see the header on why forward Euler).
  // In position the filter runs on with the full omega_d, so that xidot = -A (x + q) is the
  // one full control would see on leaving; the integrator keeps its value.
  x_ -= period_s_ * theta;  // (15)
  if (!in.in_position) xi_ += period_s_ * xi_dot;
}

Vec2 SyntheticVelocityController::feedforward(const CartesianReference& ref,
                                              const Vec2& q) const noexcept {
  Vec2 y, omega_ref, omegadot_ref;
  if (!secondary_loop(ref, q, Vec2::Zero(), y, omega_ref, omegadot_ref)) return Vec2::Zero();
  return dyn_.inertia(q) * omegadot_ref + dyn_.nonlinear_terms(q, omega_ref);
}

}  // namespace armctl
