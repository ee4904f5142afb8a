#include "hal/sim/unmodeled.h"

#include <algorithm>
#include <cmath>

namespace armctl {

namespace {
// Karnopp's velocity window [rad/s]: a joint of static friction this slow (or whose velocity
// changed sign over the last substep) is at rest if the torque that would hold it is within its
// breakaway level. 1e-4 rad/s moves the arm 1e-7 rad in a 1 ms sample, far below a count.
constexpr double kStickWindow_rad_s = 1e-4;
// Beyond (qdot / v)^2 = 40 the Stribeck term is below 5e-18 of a_j: not evaluated.
constexpr double kStribeckCutoff = 40.0;
// sin(x) and cos(x) for the small angles n dq of a substep (24 cycles at 10 rad/s over 0.1 ms:
// 0.024): Taylor to x^7 and x^6, which at |x| <= 0.2 errs by below 1e-10; beyond, the library's.
void small_sincos(double x, double& s, double& c) noexcept {
  const double x2 = x * x;
  if (x2 <= 0.04) {
    s = x * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0)));
    c = 1.0 - x2 / 2.0 * (1.0 - x2 / 12.0 * (1.0 - x2 / 30.0));
  } else {
    s = std::sin(x);
    c = std::cos(x);
  }
}

}  // namespace

bool UnmodeledParams::any() const noexcept {
  bool on = dac_bits > 0 || output_delay_ticks > 0;
  for (int j = 0; j < 2; ++j) {
    const auto i = static_cast<std::size_t>(j);
    on = on || static_friction_V(j) > 0.0 || amplifier_bandwidth_hz(j) > 0.0 ||
         (cogging_V(j) > 0.0 && cogging_cycles_per_rev[i] > 0);
  }
  return on;
}

Vec2 UnmodeledPlant::quantise(const Vec2& u_V, double u_limit_V) const noexcept {
  if (p_.dac_bits <= 0) return u_V;
  // A bipolar D/A of N bits: codes -2^(N-1) .. 2^(N-1) - 1 of 2 u_limit / 2^N volts each.
  const double levels = std::ldexp(1.0, p_.dac_bits);  // 2^N
  const double step_V = 2.0 * u_limit_V / levels;
  const double top = levels / 2.0 - 1.0;
  Vec2 out;
  for (int j = 0; j < 2; ++j)
    out(j) = std::clamp(std::round(u_V(j) / step_V), -levels / 2.0, top) * step_V;
  return out;
}

double UnmodeledPlant::breakaway(const Dynamics& dyn, int j, double direction) const noexcept {
  // theta_9/theta_10 (joint 1) and theta_11/theta_12 (joint 2), by direction, as in (47).
  const std::size_t i = 8 + 2 * static_cast<std::size_t>(j) + (direction < 0.0 ? 1 : 0);
  return dyn.theta()[i] + p_.static_friction_V(j);
}

UnmodeledPlant::UnmodeledPlant(const UnmodeledParams& p) noexcept : p_(p) {
  delay_line_.fill(Vec2::Zero());  // the D/A at 0 V before the first write (Eigen leaves it unset)
  for (int j = 0; j < 2; ++j) {
    const int n = p.cogging_cycles_per_rev[static_cast<std::size_t>(j)];
    if (p.cogging_V(j) > 0.0 && n > 0) cycles_(j) = n;
  }
}

Vec2 UnmodeledPlant::stribeck(const Vec2& qdot) const noexcept {
  Vec2 f = Vec2::Zero();
  for (int j = 0; j < 2; ++j) {
    const double a = p_.static_friction_V(j);
    const double v = qdot(j);
    if (a > 0.0 && v != 0.0) {
      const double x = v / p_.stribeck_velocity_rad_s(j);
      if (x * x < kStribeckCutoff) f(j) = std::copysign(a * std::exp(-x * x), v);
    }
  }
  return f;
}

void UnmodeledPlant::set_ripple_origin(const Vec2& q) noexcept {
  for (int j = 0; j < 2; ++j) {
    if (cycles_(j) == 0.0) continue;
    const double phase = cycles_(j) * q(j);
    ripple_sin_(j) = p_.cogging_V(j) * std::sin(phase);
    ripple_cos_(j) = p_.cogging_V(j) * std::cos(phase);
  }
}

Vec2 UnmodeledPlant::cogging(const Vec2& dq) const noexcept {
  Vec2 f = Vec2::Zero();
  for (int j = 0; j < 2; ++j) {
    if (cycles_(j) == 0.0) continue;
    // c sin(n (q + dq)) = c sin(n q) cos(n dq) + c cos(n q) sin(n dq)
    double s, c;
    small_sincos(cycles_(j) * dq(j), s, c);
    f(j) = ripple_sin_(j) * c + ripple_cos_(j) * s;
  }
  return f;
}

void UnmodeledPlant::advance_ripple(const Vec2& dq) noexcept {
  for (int j = 0; j < 2; ++j) {
    if (cycles_(j) == 0.0) continue;
    double s, c;
    small_sincos(cycles_(j) * dq(j), s, c);
    const double sin_next = ripple_sin_(j) * c + ripple_cos_(j) * s;
    ripple_cos_(j) = ripple_cos_(j) * c - ripple_sin_(j) * s;
    ripple_sin_(j) = sin_next;
  }
}

Vec2 UnmodeledPlant::acceleration(const Dynamics& dyn, const Vec2& q, const Vec2& qdot,
                                  const Vec2& drive_V,
                                  const std::array<bool, 2>& held) const noexcept {
  const Vec2 drive = drive_V - stribeck(qdot);  // [V]
  if (!held[0] && !held[1]) return dyn.acceleration(q, qdot, drive);
  if (held[0] && held[1]) return Vec2::Zero();
  // One joint locked: the other's row of (43) with qddot_locked = 0.
  const Mat2 m = dyn.inertia(q);
  const Vec2 r = drive - dyn.nonlinear_terms(q, qdot);
  if (held[0]) return {0.0, r(1) / m(1, 1)};
  return {r(0) / m(0, 0), 0.0};
}

bool UnmodeledPlant::holds(const Dynamics& dyn, const Vec2& q, const Vec2& qdot,
                           const std::array<bool, 2>& held) const noexcept {
  // The friction torque each held joint must supply: its row of (43) with the held joints'
  // qddot = 0 and the free joint's qddot from its own row.
  const Mat2 m = dyn.inertia(q);
  Vec2 f = joint_torque(tau_) - ripple_sin_ - stribeck(qdot) - dyn.nonlinear_terms(q, qdot);
  if (!held[0]) f(1) -= m(1, 0) * f(0) / m(0, 0);
  if (!held[1]) f(0) -= m(0, 1) * f(1) / m(1, 1);
  for (int j = 0; j < 2; ++j) {
    if (held[static_cast<std::size_t>(j)] && std::abs(f(j)) > breakaway(dyn, j, f(j))) return false;
  }
  return true;
}

void UnmodeledPlant::decide_sticking(const Dynamics& dyn, const Vec2& q, Vec2& qdot) noexcept {
  std::array<bool, 2> candidate{};
  Vec2 rest = qdot;
  for (int j = 0; j < 2; ++j) {
    const auto i = static_cast<std::size_t>(j);
    candidate[i] = p_.static_friction_V(j) > 0.0 &&
                   (stuck_[i] || crossed_[i] || std::abs(qdot(j)) <= kStickWindow_rad_s);
    if (candidate[i]) rest(j) = 0.0;
  }
  stuck_ = {false, false};
  if (candidate[0] && candidate[1] && holds(dyn, q, rest, {true, true})) {
    stuck_ = {true, true};
  } else {
    for (int j = 0; j < 2; ++j) {
      if (!candidate[static_cast<std::size_t>(j)]) continue;
      const std::array<bool, 2> one{j == 0, j == 1};
      Vec2 v = qdot;
      v(j) = 0.0;
      if (holds(dyn, q, v, one)) {
        stuck_ = one;
        break;
      }
    }
  }
  for (int j = 0; j < 2; ++j)
    if (stuck_[static_cast<std::size_t>(j)]) qdot(j) = 0.0;
}

void UnmodeledPlant::step(const Dynamics& dyn, const Vec2& u_V, const Vec2& gain,
                          const Vec2& external_V, double h, int substeps, Vec2& q,
                          Vec2& qdot) noexcept {
  gain_ = gain;
  external_V_ = external_V;
  // Transport delay: the value written output_delay_ticks samples ago reaches the amplifier.
  const std::size_t len = delay_line_.size();
  delay_line_[head_] = u_V;
  const Vec2 u = delay_line_[(head_ + len - static_cast<std::size_t>(p_.output_delay_ticks)) % len];
  head_ = (head_ + 1) % len;
  // The amplifier's lag, solved exactly for its input held over the sample:
  // tau(t) = u + (tau(0) - u) e^(-2 pi f t); f = 0 is ideal (decay 0: tau = u).
  Vec2 decay_half = Vec2::Zero();
  for (int j = 0; j < 2; ++j) {
    const double f = p_.amplifier_bandwidth_hz(j);
    if (f > 0.0)
      decay_half(j) = std::exp(-M_PI * f * h);
    else
      tau_(j) = u(j);  // an ideal amplifier follows at once
  }
  const Vec2 decay_full = decay_half.cwiseProduct(decay_half);
  set_ripple_origin(q);  // exact once a sample; rotated by the angle-sum formula per substep
  for (int i = 0; i < substeps; ++i) {
    decide_sticking(dyn, q, qdot);
    const Vec2 tau_mid = u + (tau_ - u).cwiseProduct(decay_half);
    const Vec2 tau_end = u + (tau_ - u).cwiseProduct(decay_full);
    const Vec2 v0 = qdot;
    // Classical RK4 on (q, qdot), the torque at each stage's time, the stuck joints locked.
    const Vec2 a1 = acceleration(dyn, q, v0, joint_torque(tau_) - ripple_sin_, stuck_);
    const Vec2 v1 = v0 + 0.5 * h * a1;
    const Vec2 d2 = 0.5 * h * v0;
    const Vec2 a2 = acceleration(dyn, q + d2, v1, joint_torque(tau_mid) - cogging(d2), stuck_);
    const Vec2 v2 = v0 + 0.5 * h * a2;
    const Vec2 d3 = 0.5 * h * v1;
    const Vec2 a3 = acceleration(dyn, q + d3, v2, joint_torque(tau_mid) - cogging(d3), stuck_);
    const Vec2 v3 = v0 + h * a3;
    const Vec2 d4 = h * v2;
    const Vec2 a4 = acceleration(dyn, q + d4, v3, joint_torque(tau_end) - cogging(d4), stuck_);
    const Vec2 dq = (h / 6.0) * (v0 + 2.0 * v1 + 2.0 * v2 + v3);
    q += dq;
    advance_ripple(dq);
    qdot += (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
    tau_ = tau_end;
    for (int j = 0; j < 2; ++j) crossed_[static_cast<std::size_t>(j)] = v0(j) * qdot(j) < 0.0;
  }
}

}  // namespace armctl
