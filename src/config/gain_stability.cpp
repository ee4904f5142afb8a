#include "config/gain_stability.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "config/schema.h"
#include "model/dynamics.h"

namespace armctl {

// Named, not anonymous: the unity build shares one anonymous namespace across files.
namespace gain_stability_detail {

constexpr double kDeg = M_PI / 180.0;

template <int N>
double spectral_radius(const Eigen::Matrix<double, N, N>& m) {
  if (!m.allFinite()) return INFINITY;
  const Eigen::EigenSolver<Eigen::Matrix<double, N, N>> es(m, false);
  if (es.info() != Eigen::Success) return INFINITY;
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

// q2 [rad] where the loop may run: within the joint limits, the tip within limits.workspace_*
// and |det J| = l1 l2 |sin q2| above limits.det_j_min_m2 (elsewhere the safety layer faults),
// every 10 deg, at the joint limits and at the workspace's edges; 90 deg if none qualifies.
std::vector<double> elbow_postures(const RigParams& model, const LimitsConfig& limits) {
  const double l1 = model.l1_m, l2 = model.l2_m;
  const double lo = limits.q_min_deg(1), hi = limits.q_max_deg(1);
  std::vector<double> out;
  const auto take = [&](double deg) {
    const double q2 = deg * kDeg;
    const double r = std::sqrt(l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * std::cos(q2));  // |h(q)| [m]
    const bool inside = deg >= lo && deg <= hi && r >= limits.workspace_r_min_m * (1.0 - 1e-9) &&
                        r <= limits.workspace_r_max_m * (1.0 + 1e-9) &&
                        std::abs(l1 * l2 * std::sin(q2)) >= limits.det_j_min_m2;
    if (inside) out.push_back(q2);
  };
  take(lo);
  for (double d = std::ceil(lo / 10.0) * 10.0; d < hi; d += 10.0) take(d);
  take(hi);
  // The workspace's edges, on both elbow branches: cos q2 = (r^2 - l1^2 - l2^2) / (2 l1 l2).
  for (const double r : {limits.workspace_r_min_m, limits.workspace_r_max_m}) {
    const double c = (r * r - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
    if (c < -1.0 || c > 1.0) continue;
    take(std::acos(c) / kDeg);
    take(-std::acos(c) / kDeg);
  }
  if (out.empty()) out.push_back(90.0 * kDeg);
  return out;
}

using Mat8 = Eigen::Matrix<double, 8, 8>;

// The 8-state map of the header, states [dq, v, z, xi], at elbow angle q2 [rad] with the
// kinematic loop at rate ko [1/s] (G = ko I).
Mat8 synthetic_velocity_map(const Dynamics& dyn, const SyntheticVelocityGains& g, double q2,
                            double ko, double t) {
  const Mat2 b = dyn.inertia(Vec2(0.0, q2)).inverse();         // M depends on q2 only (44)
  const Mat2 bz = b * (-g.kp.cwiseProduct(g.a)).asDiagonal();  // M^-1 du/dz
  const Mat2 bi = b * g.ki.asDiagonal();                       // M^-1 du/dxi
  const Mat2 i2 = Mat2::Identity();
  const Mat2 a = g.a.asDiagonal();
  Mat8 m = Mat8::Zero();
  m.block<2, 2>(0, 0) = i2;
  m.block<2, 2>(0, 2) = t * i2;
  m.block<2, 2>(0, 4) = 0.5 * t * t * bz;
  m.block<2, 2>(0, 6) = 0.5 * t * t * bi;
  m.block<2, 2>(2, 2) = i2;
  m.block<2, 2>(2, 4) = t * bz;
  m.block<2, 2>(2, 6) = t * bi;
  m.block<2, 2>(4, 0) = t * ko * i2;
  m.block<2, 2>(4, 2) = t * i2;
  m.block<2, 2>(4, 4) = i2 - t * a + 0.5 * t * t * bz;
  m.block<2, 2>(4, 6) = 0.5 * t * t * bi;
  m.block<2, 2>(6, 4) = -t * a;
  m.block<2, 2>(6, 6) = i2;
  return m;
}

// A gain of a gains section: its key, unit and member (the schema's order).
template <class Gains>
struct GainField {
  const char* key;
  const char* unit;
  Vec2 Gains::*member;
};
template <class Gains>
struct GainFields {
  std::vector<GainField<Gains>> out;
  template <class S, class R>
  void real(Vec2 S::*m, const FieldDoc& d, R) {
    out.push_back({d.key, d.unit, m});
  }
  template <class S>
  void custom(Vec2 S::*m, const FieldDoc& d, Custom) {
    out.push_back({d.key, d.unit, m});
  }
};
template <class Gains>
std::vector<GainField<Gains>> gain_fields() {
  GainFields<Gains> v;
  Schema<Gains>::visit(v);
  return v.out;
}

// The boundary between a stable value `good` and an unstable `bad` of one gain, either above
// the other, the rest fixed (geometric bisection: the gains span decades).
template <class Gains, class Stable>
double stability_bound(Gains g, Vec2 Gains::*m, int i, double good, double bad,
                       const Stable& stable) {
  for (int k = 0; k < 60 && std::max(good, bad) / std::min(good, bad) > 1.0 + 1e-6; ++k) {
    const double mid = std::sqrt(good * bad);
    (g.*m)(i) = mid;
    (stable(g) ? good : bad) = mid;
  }
  return good;
}

template <class Gains, class Stable>
GainRefusal first_unstable(const char* section, const Gains& next, const Gains& baseline,
                           double period_s, const Stable& stable) {
  if (stable(next)) return {};
  char buf[320];
  if (!stable(baseline)) {
    std::snprintf(buf, sizeof buf,
                  "these gains make the loop unstable at loop.period_s = %g s (the linearised "
                  "error dynamics' spectral radius is over 1, docs/paper-notes.md)",
                  period_s);
    return {std::string("controller.") + section, buf};
  }
  Gains g = baseline;
  for (const GainField<Gains>& f : gain_fields<Gains>()) {
    for (int i = 0; i < 2; ++i) {
      const double from = (g.*f.member)(i), to = (next.*f.member)(i);
      if (from == to) continue;
      (g.*f.member)(i) = to;
      if (stable(g)) continue;
      const bool up = to > from;
      const double bound = stability_bound(g, f.member, i, from, to, stable);
      std::snprintf(buf, sizeof buf,
                    "joint %d: %g %s makes the loop unstable at loop.period_s = %g s (its "
                    "linearised error dynamics, docs/paper-notes.md); with the other gains it "
                    "must stay %s %.4g %s",
                    i + 1, to, f.unit, period_s, up ? "below" : "above", bound, f.unit);
      return {std::string("controller.") + section + "." + f.key, buf};
    }
  }
  return {};
}

template <class Gains>
std::optional<std::string> first_big_step(const char* section, const Gains& running,
                                          const Gains& next, double factor) {
  for (const GainField<Gains>& f : gain_fields<Gains>()) {
    for (int i = 0; i < 2; ++i) {
      const double from = (running.*f.member)(i), to = (next.*f.member)(i);
      const double step = std::max(to / from, from / to);
      if (!(step <= factor)) {
        char buf[400];
        std::snprintf(buf, sizeof buf,
                      "controller.%s.%s joint %d: %g -> %g %s is a step of %.3gx, over "
                      "limits.max_gain_step_factor = %g while the arm moves; step in smaller "
                      "changes, reload with --force, or stop and release first (nothing was "
                      "applied)",
                      section, f.key, i + 1, from, to, f.unit, step, factor);
        return std::string(buf);
      }
    }
  }
  return std::nullopt;
}

}  // namespace gain_stability_detail

double synthetic_velocity_spectral_radius(const RigParams& model, const SyntheticVelocityGains& g,
                                          const LimitsConfig& limits, double period_s) {
  const Dynamics dyn(model.theta);
  double worst = 0.0;
  for (const double q2 : gain_stability_detail::elbow_postures(model, limits)) {
    for (const double ko : {g.ko(0), g.ko(1)}) {
      worst = std::max(
          worst, gain_stability_detail::spectral_radius(
                     gain_stability_detail::synthetic_velocity_map(dyn, g, q2, ko, period_s)));
    }
  }
  return worst;
}

double inverse_dynamics_spectral_radius(const InverseDynamicsGains& g, double period_s) {
  const double t = period_s;
  double worst = 0.0;
  for (int i = 0; i < 2; ++i) {
    // a = ke e + kp_prev e_prev; states [e, v, e_prev].
    const double ke = -g.kp(i) - g.kv(i) / t, kprev = g.kv(i) / t;
    Eigen::Matrix3d m;
    m << 1.0 + 0.5 * t * t * ke, t, 0.5 * t * t * kprev,  //
        t * ke, 1.0, t * kprev,                           //
        1.0, 0.0, 0.0;
    worst = std::max(worst, gain_stability_detail::spectral_radius(m));
  }
  return worst;
}

GainRefusal unstable_gains(const Config& c, const ControllerConfig& baseline) {
  const double t = c.loop.period_s;
  const auto sv_stable = [&](const SyntheticVelocityGains& g) {
    return synthetic_velocity_spectral_radius(c.model, g, c.limits, t) < 1.0;
  };
  const auto id_stable = [&](const InverseDynamicsGains& g) {
    return inverse_dynamics_spectral_radius(g, t) < 1.0;
  };
  if (GainRefusal r = gain_stability_detail::first_unstable(
          gain_section(ControllerKind::kSyntheticVelocity), c.controller.synthetic_velocity,
          baseline.synthetic_velocity, t, sv_stable))
    return r;
  return gain_stability_detail::first_unstable(gain_section(ControllerKind::kInverseDynamics),
                                               c.controller.inverse_dynamics,
                                               baseline.inverse_dynamics, t, id_stable);
}

std::optional<std::string> gain_step_refusal(const Config& running, const Config& next) {
  const double factor = running.limits.max_gain_step_factor;
  if (running.controller.type == ControllerKind::kSyntheticVelocity) {
    return gain_stability_detail::first_big_step(gain_section(ControllerKind::kSyntheticVelocity),
                                                 running.controller.synthetic_velocity,
                                                 next.controller.synthetic_velocity, factor);
  }
  return gain_stability_detail::first_big_step(gain_section(ControllerKind::kInverseDynamics),
                                               running.controller.inverse_dynamics,
                                               next.controller.inverse_dynamics, factor);
}

}  // namespace armctl
