#include "config/config_checks.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "config/feasibility.h"
#include "config/gain_stability.h"
#include "config/trajectory_file.h"
#include "model/dynamics.h"
#include "model/kinematics.h"
#include "model/trajectory.h"

namespace armctl::config_yaml {

// Can the arm follow the circle at all? Over one lap (1 mrad of phase apart), through the
// inverse kinematics (50)-(52) and the model's inverse dynamics (55) without feedback: the
// joint speeds must stay below limits.max_joint_speed_rad_s (faster is what an encoder glitch
// looks like) and the feedforward voltage below 90 % of limits.u_max_V (the rest is for
// feedback). A refusal names the time, the joint, the value and the limit.
namespace {

constexpr double kDeg = M_PI / 180.0;

void check_circle_feasible(Reader& r, const YAML::Node& root, const Config& c) {
  const YAML::Node n = root["trajectory"];
  const YAML::Mark mark = n.IsDefined() ? n.Mark() : root.Mark();
  const Kinematics kin(c.model);
  const Dynamics dyn(c.model.theta);
  const CircleTrajectory circle(c.trajectory.circle());
  const double lap_s = 2.0 * M_PI * c.trajectory.radius_m / c.trajectory.speed_mps;
  constexpr double kFeedforwardShare = 0.9;
  char buf[200];
  for (int k = 0; k < 6284; ++k) {
    const double t = lap_s * k / 6284.0;
    const CartesianReference ref = circle.at(t);
    JointReference jr;
    if (!joint_reference(kin, ref.y, ref.ydot, ref.yddot, jr)) continue;  // reach: checked above
    const Vec2 u = dyn.inertia(jr.q) * jr.qddot + dyn.nonlinear_terms(jr.q, jr.qdot);
    for (int i = 0; i < 2; ++i) {
      const double speed = std::abs(jr.qdot(i));  // [rad/s]
      const double volts = std::abs(u(i));        // [V]
      if (speed > c.limits.max_joint_speed_rad_s) {
        std::snprintf(buf, sizeof buf,
                      "at t = %.3f s joint %d speed %.3g rad/s exceeds "
                      "limits.max_joint_speed_rad_s = %.3g rad/s (trajectory.speed_mps too high)",
                      t, i + 1, speed, c.limits.max_joint_speed_rad_s);
        r.error(mark, "trajectory", buf);
        return;
      }
      if (!(volts <= kFeedforwardShare * c.limits.u_max_V(i))) {
        std::snprintf(buf, sizeof buf,
                      "at t = %.3f s joint %d needs %.3g V by the model's inverse dynamics, over "
                      "90 %% of limits.u_max_V = %.3g V (trajectory.speed_mps too high)",
                      t, i + 1, volts, c.limits.u_max_V(i));
        r.error(mark, "trajectory", buf);
        return;
      }
    }
  }
}

// Where an error about a section points: the section, else the document.
YAML::Mark mark_of(const YAML::Node& root, const char* section) {
  const YAML::Node n = root[section];
  return n.IsDefined() ? n.Mark() : root.Mark();
}

void check_limits_ordered(Reader& r, const YAML::Node& root, const LimitsConfig& l) {
  for (int i = 0; i < 2; ++i) {
    if (l.q_min_deg(i) >= l.q_max_deg(i)) {
      r.error(mark_of(root, "limits"), "limits.q_min_deg",
              "expected q_min_deg < q_max_deg for joint " + std::to_string(i + 1));
    }
  }
  if (l.workspace_r_min_m >= l.workspace_r_max_m) {
    r.error(mark_of(root, "limits"), "limits.workspace_r_min_m",
            "expected workspace_r_min_m < workspace_r_max_m");
  }
}

// The radii |y| [m] the circle spans: [| |centre| - r0 |, |centre| + r0]. false if the circle
// cannot be followed at all (around the base axis, or out of reach): no further check of it.
bool check_circle_radii(Reader& r, const YAML::Node& root, const Config& c, const Kinematics& kin) {
  const auto& l = c.limits;
  const double c_norm = c.trajectory.centre_m.norm();
  const double r_lo = std::abs(c_norm - c.trajectory.radius_m);
  const double r_hi = c_norm + c.trajectory.radius_m;
  char buf[160];
  if (c.trajectory.radius_m >= c_norm) {
    // Around (or through) the base axis joint 1 turns a full revolution per lap: the inverse
    // kinematics (50) jumps by 2 pi and the measured q1 leaves any joint limit.
    std::snprintf(buf, sizeof buf,
                  "the circle (radius %.4f m) encloses the base axis (|centre_m| = %.4f m); "
                  "joint 1 would turn without bound",
                  c.trajectory.radius_m, c_norm);
    r.error(mark_of(root, "trajectory"), "trajectory", buf);
    return false;
  }
  if (r_hi > kin.reach_max() || r_lo < kin.reach_min()) {
    std::snprintf(buf, sizeof buf,
                  "the circle spans |y| in [%.4f, %.4f] m, outside the reach [%.4f, %.4f] m", r_lo,
                  r_hi, kin.reach_min(), kin.reach_max());
    r.error(mark_of(root, "trajectory"), "trajectory", buf);
    return false;
  }
  if (r_hi > l.workspace_r_max_m || r_lo < l.workspace_r_min_m) {
    std::snprintf(buf, sizeof buf,
                  "the circle spans |y| in [%.4f, %.4f] m, outside limits.workspace [%.4f, %.4f] m",
                  r_lo, r_hi, l.workspace_r_min_m, l.workspace_r_max_m);
    r.error(mark_of(root, "trajectory"), "trajectory", buf);
  }
  return true;
}

// The postures along the circle, sampled 1 mrad apart (the extremes of det J lie on it): away
// from singular ones and within the joint limits. true if both hold.
bool check_circle_postures(Reader& r, const YAML::Node& root, const Config& c,
                           const Kinematics& kin) {
  const auto& l = c.limits;
  double det_min = 1e9;
  bool out_of_joint_limits = false;
  for (int k = 0; k < 6284; ++k) {
    const double phase = k * 1e-3;  // [rad] along the circle
    const Vec2 y =
        c.trajectory.centre_m + c.trajectory.radius_m * Vec2(std::sin(phase), std::cos(phase));
    Vec2 q;
    if (!kin.inverse(y, q)) continue;
    det_min = std::min(det_min, std::abs(kin.jacobian_det(q)));
    const Vec2 q_deg = q / kDeg;
    for (int i = 0; i < 2; ++i) {
      const double wrapped = std::remainder(q_deg(i), 360.0);
      if (wrapped < l.q_min_deg(i) || wrapped > l.q_max_deg(i)) out_of_joint_limits = true;
    }
  }
  if (det_min < l.det_j_min_m2) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "the circle comes within |det J| = %.3g m^2 of a singular posture, below "
                  "limits.det_j_min_m2 = %.3g",
                  det_min, l.det_j_min_m2);
    r.error(mark_of(root, "trajectory"), "trajectory", buf);
  }
  if (out_of_joint_limits) {
    r.error(mark_of(root, "trajectory"), "trajectory",
            "the circle needs joint angles outside limits.q_min_deg/q_max_deg");
  }
  return det_min >= l.det_j_min_m2 && !out_of_joint_limits;
}

// The start posture must itself be within the limits, or the loop faults on its first tick.
// On the rig it is where the counters were preloaded (hal.comedi.encoders[].q0_deg).
void check_start_posture(Reader& r, const YAML::Node& root, const Config& c,
                         const Kinematics& kin) {
  const auto& l = c.limits;
  const bool rig = c.hal.backend == HalBackend::kComedi;
  const Vec2 q0 = rig ? Vec2(c.hal.comedi.encoder_q0_deg[0], c.hal.comedi.encoder_q0_deg[1]) * kDeg
                      : Vec2(c.plant.q0_deg * kDeg);
  const double r0 = kin.forward(q0).norm();
  if (r0 < l.workspace_r_min_m || r0 > l.workspace_r_max_m ||
      std::abs(kin.jacobian_det(q0)) < l.det_j_min_m2) {
    r.error(mark_of(root, rig ? "hal" : "plant"),
            rig ? "hal.comedi.encoders.q0_deg" : "plant.q0_deg",
            "the start posture lies outside limits.workspace or near a singular posture");
  }
}

// A kind's sub-section given while another kind is selected is a mistake (it would be ignored),
// as is a kind whose own keys are missing.
bool check_kind_keys(Reader& r, const YAML::Node& root, const TrajectoryConfig& t) {
  const YAML::Node n = root["trajectory"];
  if (!n.IsDefined() || !n.IsMap()) return true;
  struct Own {
    const char* key;
    TrajectoryKind kind;
  };
  constexpr Own kOwn[] = {{"lemniscate", TrajectoryKind::kLemniscate},
                          {"waypoints", TrajectoryKind::kWaypoints},
                          {"file", TrajectoryKind::kFile},
                          {"joint_fourier", TrajectoryKind::kJointFourier},
                          {"radius_m", TrajectoryKind::kCircle},
                          {"centre_m", TrajectoryKind::kCircle},
                          {"speed_mps", TrajectoryKind::kCircle}};
  bool ok = true;
  for (const Own& o : kOwn) {
    if (n[o.key].IsDefined() && o.kind != t.kind) {
      r.error(n[o.key].Mark(), std::string("trajectory.") + o.key,
              std::string("given, but trajectory.kind is ") + to_string(t.kind) + " (this key is " +
                  to_string(o.kind) + "'s)");
      ok = false;
    }
  }
  const char* needs = t.kind == TrajectoryKind::kWaypoints      ? "waypoints"
                      : t.kind == TrajectoryKind::kFile         ? "file"
                      : t.kind == TrajectoryKind::kJointFourier ? "joint_fourier"
                                                                : nullptr;
  if (needs != nullptr && !n[needs].IsDefined()) {
    r.error(n.Mark(), std::string("trajectory.") + needs,
            std::string("missing (required for kind ") + to_string(t.kind) + ")");
    ok = false;
  }
  if (t.kind == TrajectoryKind::kWaypoints && t.waypoints.points_m.size() < 2) ok = false;
  if (t.kind == TrajectoryKind::kFile && t.file.samples.size() < 2) ok = false;
  return ok;
}

// Every kind: sampled at T over its duration through the limits (config/feasibility.h).
// The file kind's samples must also be smooth enough to track: their spline's acceleration
// within kFileMaxAccel (a rough file shows as spikes between samples, named by row).
constexpr double kFileMaxAccelMps2 = 20.0;

void check_sampled(Reader& r, const YAML::Node& root, const Config& c) {
  try {
    const Trajectory t(c.trajectory, c.model);
    const std::vector<int>& lines = c.trajectory.file.lines;
    if (c.trajectory.kind == TrajectoryKind::kFile) {
      if (const auto rough = check_file_smoothness(t, c.loop.period_s, kFileMaxAccelMps2, lines)) {
        r.error(mark_of(root, "trajectory"), "trajectory.file",
                c.trajectory.file.path + ": " + *rough);
        return;
      }
    }
    if (Violation v = check_trajectory(c, t)) {
      // file_row_at gives the sample's index; the file's line is what a person looks for.
      if (v.file_row > 0 && static_cast<std::size_t>(v.file_row) <= lines.size())
        v.file_row = lines[static_cast<std::size_t>(v.file_row) - 1];
      r.error(mark_of(root, "trajectory"), "trajectory", describe(v));
    }
  } catch (const std::invalid_argument& e) {
    r.error(mark_of(root, "trajectory"), "trajectory", e.what());
  }
}

// Gains the loop cannot run stably at loop.period_s (gain_stability.h), the key's node marked. A
// file is judged from the paper's gains: the first gain that, changed from them, breaks
// stability is named with its bound.
void check_gain_stability(Reader& r, const YAML::Node& root, const Config& c) {
  const GainRefusal g = unstable_gains(c, ControllerConfig{});
  if (!g) return;
  // g.key is controller.SECTION[.GAIN]: the deepest of those nodes the file has.
  const std::string rest = g.key.substr(std::string("controller.").size());
  const std::size_t dot = rest.find('.');
  const YAML::Node ctl = root["controller"];
  YAML::Mark mark = ctl.IsDefined() ? ctl.Mark() : root.Mark();
  if (ctl.IsMap()) {
    const YAML::Node sec = ctl[rest.substr(0, dot)];
    if (sec.IsDefined()) mark = sec.Mark();
    if (sec.IsMap() && dot != std::string::npos) {
      const YAML::Node gain = sec[rest.substr(dot + 1)];
      if (gain.IsDefined()) mark = gain.Mark();
    }
  }
  r.error(mark, g.key, g.what);
}

// plant.unmodeled: a joint with static friction needs a Stribeck velocity (the curve's width),
// the node of stribeck_velocity_rad_s marked (else static_friction_V's).
void check_stribeck(Reader& r, const YAML::Node& root, const UnmodeledConfig& u) {
  for (int j = 0; j < 2; ++j) {
    if (!(u.static_friction_V(j) > 0.0) || u.stribeck_velocity_rad_s(j) > 0.0) continue;
    YAML::Mark mark = root.Mark();
    const YAML::Node plant = root.IsMap() ? root["plant"] : YAML::Node();
    const YAML::Node sec = plant.IsMap() ? plant["unmodeled"] : YAML::Node();
    if (sec.IsMap()) {
      const YAML::Node v = sec["stribeck_velocity_rad_s"];
      mark = v.IsDefined() ? v.Mark() : sec["static_friction_V"].Mark();
    }
    r.error(mark, "plant.unmodeled.stribeck_velocity_rad_s",
            "joint " + std::to_string(j + 1) +
                ": expected a velocity > 0 [rad/s] where plant.unmodeled.static_friction_V > 0");
    return;
  }
}

}  // namespace

void validate_whole(Reader& r, const YAML::Node& root, const Config& c) {
  validate_whole(r, root, r, root, c);
}

void validate_whole(Reader& r, const YAML::Node& root, Reader& tr, const YAML::Node& troot,
                    const Config& c) {
  const Kinematics kin(c.model);
  check_limits_ordered(r, root, c.limits);
  check_gain_stability(r, root, c);
  check_stribeck(r, root, c.plant.unmodeled);
  if (!check_kind_keys(tr, troot, c.trajectory)) return;
  if (c.trajectory.kind == TrajectoryKind::kCircle) {
    // The whole circle must be reachable, inside the workspace limits and away from singular
    // postures (exact checks of its geometry, with messages that name the circle's keys).
    if (!check_circle_radii(tr, troot, c, kin)) return;
    if (check_circle_postures(tr, troot, c, kin)) check_circle_feasible(tr, troot, c);
  }
  check_start_posture(r, root, c, kin);
  if (r.errors_empty()) check_sampled(tr, troot, c);
}

void check_socket_path(Reader& r, const YAML::Node& root, const Config& c) {
  const std::string& path = c.socket.path;
  if (path.empty() || path.size() >= 108 || path.find('\0') != std::string::npos) {
    const YAML::Node n = root["socket"];
    r.error(n.IsDefined() ? n.Mark() : root.Mark(), "socket.path",
            "expected a socket path of 1..107 characters without NUL bytes");
  }
}

}  // namespace armctl::config_yaml
