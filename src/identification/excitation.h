// Excitation design for identification: a joint_fourier trajectory (model/trajectory.h) whose
// coefficients minimise the condition number of the identification's regressor over one
// period, the usual periodic excitation (a finite Fourier series per joint, so that the run can
// be averaged over whole periods and its spectrum is known), subject to the rig's limits.
//
// The cost is the larger of the two joints' condition numbers of the column-normalised
// regressor Y(q, qdot, qddot) (identification/regressor.h), sampled over a period with the
// analytic derivatives of the series, leaving out what the fit leaves out (a joint's rows
// below IdentificationOptions::min_speed_rad_s). The constraints, sampled alike, with margins:
// the joint limits, the workspace annulus, the |det J| floor, the design's speed and
// acceleration limits (and the configuration's), and the voltage the configuration's model
// predicts, within voltage_share of limits.u_max_V. They enter as a quadratic penalty; the
// minimiser is Nelder-Mead from several seeded starts (deterministic for a seed). The result is
// then checked as any trajectory is, by parse_config's feasibility rules
// (config/feasibility.h), its amplitudes scaled down until it passes.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "config/config.h"
#include "identification/dataset.h"

namespace armctl {

struct ExcitationOptions {
  double duration_s = 60.0;
  double period_s = 5.0;           // the base period; the run holds round(duration / period) [s]
  int harmonics = 5;               // per joint
  double max_speed_rad_s = 6.0;    // also limits.max_joint_speed_rad_s [rad/s]
  double max_accel_rad_s2 = 60.0;  // also limits.max_joint_accel_rad_s2 [rad/s^2]
  double voltage_share = 0.5;      // of limits.u_max_V, by the configuration's model
  double joint_margin_deg = 10.0;  // inside limits.q_min_deg .. q_max_deg [deg]
  double workspace_margin_m = 0.01;
  double det_j_factor = 1.5;  // |det J| >= this x limits.det_j_min_m2
  int starts = 6;             // Nelder-Mead starts
  int evaluations = 4000;     // per start
  std::uint64_t seed = 1;
  double min_speed_rad_s = IdentificationOptions{}.min_speed_rad_s;  // as the fit leaves out
  double slow_window_s = IdentificationOptions{}.slow_window_s;
  // Where the run starts and ends, at rest [deg]; unset: plant.q0_deg (the reference posture).
  std::optional<Vec2> start_deg;
};

struct ExcitationDesign {
  JointFourierParams fourier;
  double duration_s = 0.0;
  double condition_number = 0.0;  // of the design, by the cost above
  // The same cost for a plain sinusoid: q1 = offset_1 + A sin(w t), q2 = offset_2 + A cos(w t)
  // at the base frequency about the design's offsets, A the largest that keeps the same
  // constraints. One frequency cannot identify the model: qddot_2 and qdot_1 are then
  // proportional, and the cost is that of a singular regressor (1e20).
  double sinusoid_condition_number = 0.0;
  double max_speed_rad_s = 0.0;  // of either joint over the run
  double max_accel_rad_s2 = 0.0;
  double max_model_voltage_V = 0.0;
  int scaled_down = 0;  // times the amplitudes were scaled by 0.9 to pass the check
};

// Throws IdentifyError if no feasible design is found (naming the limit that binds).
[[nodiscard]] ExcitationDesign design_excitation(const Config& c, const ExcitationOptions& opt);

// The design's cost (the condition number, as above) of any joint_fourier trajectory under c's
// limits, e.g. a hand-written one; the constraints are not checked here.
[[nodiscard]] double excitation_condition(const Config& c, const JointFourierParams& p,
                                          const ExcitationOptions& o);

// The `trajectory:` section (kind joint_fourier) as YAML, for `armctl start --trajectory FILE`;
// comment lines first, each as "# line".
[[nodiscard]] std::string excitation_yaml(const ExcitationDesign& d, const std::string& comment);

}  // namespace armctl
