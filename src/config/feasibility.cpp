#include "config/feasibility.h"

#include <cmath>
#include <cstdio>

namespace armctl {

namespace {
constexpr double kDeg = M_PI / 180.0;

const char* unit_of(Infeasibility what) noexcept {
  switch (what) {
    case Infeasibility::kReach:
    case Infeasibility::kWorkspace:
      return "m";
    case Infeasibility::kSingular:
      return "m^2";
    case Infeasibility::kJointLimit:
      return "deg";
    case Infeasibility::kJointSpeed:
      return "rad/s";
    case Infeasibility::kJointAccel:
      return "rad/s^2";
    case Infeasibility::kVoltage:
      return "V";
    case Infeasibility::kNone:
      break;
  }
  return "";
}
}  // namespace

ReferenceCheck::ReferenceCheck(const Config& c) noexcept
    : limits_(c.limits), kin_(c.model), dyn_(c.model.theta) {}

Violation ReferenceCheck::check(double t_s, const CartesianReference& ref) const noexcept {
  const LimitsConfig& l = limits_;
  Violation v;
  v.t_s = t_s;
  const double r = ref.y.norm();
  if (r > kin_.reach_max() || r < kin_.reach_min()) {
    v.what = Infeasibility::kReach;
    v.value = r;
    v.limit = r > kin_.reach_max() ? kin_.reach_max() : kin_.reach_min();
    return v;
  }
  if (r < l.workspace_r_min_m || r > l.workspace_r_max_m) {
    v.what = Infeasibility::kWorkspace;
    v.value = r;
    v.limit = r < l.workspace_r_min_m ? l.workspace_r_min_m : l.workspace_r_max_m;
    return v;
  }
  Vec2 q;
  if (!kin_.inverse(ref.y, q)) {
    v.what = Infeasibility::kReach;
    v.value = r;
    v.limit = kin_.reach_max();
    return v;
  }
  const double det = std::abs(kin_.jacobian_det(q));
  if (det < l.det_j_min_m2) {
    v.what = Infeasibility::kSingular;
    v.value = det;
    v.limit = l.det_j_min_m2;
    return v;
  }
  for (int i = 0; i < 2; ++i) {
    const double q_deg = q(i) / kDeg;
    if (q_deg < l.q_min_deg(i) || q_deg > l.q_max_deg(i)) {
      v.what = Infeasibility::kJointLimit;
      v.joint = i + 1;
      v.value = q_deg;
      v.limit = q_deg < l.q_min_deg(i) ? l.q_min_deg(i) : l.q_max_deg(i);
      return v;
    }
  }
  JointReference jr;
  if (!joint_reference(kin_, ref.y, ref.ydot, ref.yddot, jr)) {
    v.what = Infeasibility::kSingular;
    v.value = det;
    v.limit = l.det_j_min_m2;
    return v;
  }
  const Vec2 u = dyn_.inertia(jr.q) * jr.qddot + dyn_.nonlinear_terms(jr.q, jr.qdot);
  // Records the violation if value is over limit; a NaN value is over any limit.
  const auto over = [&v](Infeasibility what, double value, double limit) noexcept {
    if (value <= limit) return false;
    v.what = what;
    v.value = value;
    v.limit = limit;
    return true;
  };
  for (int i = 0; i < 2; ++i) {
    v.joint = i + 1;
    if (over(Infeasibility::kJointSpeed, std::abs(jr.qdot(i)), l.max_joint_speed_rad_s) ||
        over(Infeasibility::kJointAccel, std::abs(jr.qddot(i)), l.max_joint_accel_rad_s2) ||
        over(Infeasibility::kVoltage, std::abs(u(i)), l.feedforward_share * l.u_max_V(i))) {
      return v;
    }
  }
  return Violation{};
}

Violation check_trajectory(const Config& c, const Trajectory& t) {
  const ReferenceCheck check(c);
  const double span = std::isfinite(t.duration_s()) ? t.duration_s() : t.period_s();
  const double step = c.loop.period_s;
  // At most 10^7 samples (a 10 000 s file at 1 kHz): a bound on the supervisor's work.
  const auto n = static_cast<long long>(std::min(std::ceil(span / step), 1e7));
  Violation first;
  for (long long k = 0; k <= n; ++k) {
    const double ts = std::min(static_cast<double>(k) * step, span);
    const Violation v = check.check(ts, t.at(ts));
    if (!v) continue;
    if (!first) {
      first = v;
      first.file_row = t.file_row_at(ts);
      first.worst_value = v.value;
      first.worst_t_s = ts;
    } else if (v.what == first.what && v.joint == first.joint && v.limit == first.limit &&
               std::abs(v.value - v.limit) > std::abs(first.worst_value - first.limit)) {
      first.worst_value = v.value;
      first.worst_t_s = ts;
    }
  }
  return first;
}

namespace {

// A joint's rate or voltage over its bound: "at t = T s joint J <lead> X <unit> <bound> = L
// <unit>", the lead and the bound named per kind.
void describe_joint_bound(char* buf, std::size_t n, const Violation& v, const char* joint_word,
                          const char* lead, const char* bound) {
  const char* unit = unit_of(v.what);
  std::snprintf(buf, n, "at t = %.3f s %s %s %.3g %s %s = %.3g %s", v.t_s, joint_word, lead,
                v.value, unit, bound, v.limit, unit);
}

}  // namespace

std::string describe(const Violation& v) {
  char buf[256];
  const char* joint_word = v.joint == 1 ? "joint 1" : "joint 2";
  switch (v.what) {
    case Infeasibility::kNone:
      return "feasible";
    case Infeasibility::kReach:
      std::snprintf(buf, sizeof buf,
                    "at t = %.3f s the tip at |y| = %.4f m is out of reach (%s %.4f m)", v.t_s,
                    v.value, v.value > v.limit ? "the links reach" : "the links fold to", v.limit);
      break;
    case Infeasibility::kWorkspace:
      std::snprintf(
          buf, sizeof buf,
          "at t = %.3f s the tip at |y| = %.4f m is outside limits.workspace (%s = %.4f m)", v.t_s,
          v.value, v.value > v.limit ? "workspace_r_max_m" : "workspace_r_min_m", v.limit);
      break;
    case Infeasibility::kSingular:
      std::snprintf(buf, sizeof buf,
                    "at t = %.3f s |det J| = %.4g m^2 is below limits.det_j_min_m2 = %.4g m^2 (too "
                    "near a singular posture)",
                    v.t_s, v.value, v.limit);
      break;
    case Infeasibility::kJointLimit:
      std::snprintf(buf, sizeof buf, "at t = %.3f s %s angle %.2f deg is beyond %s = %.4g deg",
                    v.t_s, joint_word, v.value,
                    v.value < v.limit ? "limits.q_min_deg" : "limits.q_max_deg", v.limit);
      break;
    case Infeasibility::kJointSpeed:
      describe_joint_bound(buf, sizeof buf, v, joint_word, "speed",
                           "exceeds limits.max_joint_speed_rad_s");
      break;
    case Infeasibility::kJointAccel:
      describe_joint_bound(buf, sizeof buf, v, joint_word, "acceleration",
                           "exceeds limits.max_joint_accel_rad_s2");
      break;
    case Infeasibility::kVoltage:
      describe_joint_bound(buf, sizeof buf, v, joint_word, "needs",
                           "by the model's inverse dynamics, over limits.feedforward_share of "
                           "limits.u_max_V");
      break;
  }
  std::string out = buf;
  const bool worse = v.worst_t_s != v.t_s && v.worst_value != v.value;
  if (v.file_row > 0 || worse) {
    out += " (";
    if (v.file_row > 0) out += "file row " + std::to_string(v.file_row) + (worse ? "; " : "");
    if (worse) {
      std::snprintf(buf, sizeof buf, "worst %.4g %s at t = %.3f s", v.worst_value, unit_of(v.what),
                    v.worst_t_s);
      out += buf;
    }
    out += ")";
  }
  return out;
}

}  // namespace armctl
