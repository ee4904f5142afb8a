// Whether the fit's residual is what the encoders' quantisation explains, or larger, or
// structured like an effect the model (43)-(47) lacks (docs/identification.md).
//
// The floor: the recording the fitted model itself would have given. The run's motion, on the
// grid of the periods it was sampled in and smoothed by the velocity filter, is the true one;
// the fitted theta's voltage along it (Y(q, qdot, qddot) theta, held by the D/A over each tick,
// within its range) the command; its angles quantised on the run's own lattice (plus the
// configured white noise). The same pipeline
// (build_equations, fit_theta) on that recording leaves the floor's residual.
//
// The structure tests, made alike on the run and on the floor, each a partial regression of
// the residual (the fit's regressor projected out) on a column built through the same filter F:
//   ripple:    F sin(n q_j), F cos(n q_j), n = 1..ripple_harmonics (torque ripple, cogging);
//   rate:      d/dt F u: a plant that acts on u delayed by d leaves d * F du/dt (amplifier lag,
//              output delay);
//   breakaway: the residual RMS on the rows the fit leaves out near slow speeds (static,
//              Stribeck friction lives there) against the floor's there.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "analysis/telemetry_read.h"
#include "identification/dataset.h"
#include "model/kinematics.h"
#include "model/rig_params.h"

namespace armctl {

struct ResidualStructure {
  double rms_V = 0.0;               // on the fitted rows
  double slow_rms_V = 0.0;          // on the rows left out near slow speeds
  int ripple_cycles_per_rev = 0;    // n of the strongest line
  double ripple_share = 0.0;        // of the residual's square its two columns explain
  double ripple_amplitude_V = 0.0;  // its amplitude in the plant's voltage
  double rate_share = 0.0;          // of the residual's square d/dt F u explains
  double delay_s = 0.0;             // its coefficient: how late the plant acts on u [s]
};

struct JointResidual {
  ResidualStructure fit;    // the run's
  ResidualStructure floor;  // the floor recording's
  double ratio = 0.0;       // fit.rms_V / floor.rms_V
};

struct ResidualCheck {
  bool made = false;
  std::array<JointResidual, 2> joint;
  std::vector<std::string> warnings;  // one sentence per effect found
};

// The thresholds: the clean bench run's figures (docs/identification.md) with a margin.
inline constexpr double kMaxResidualToFloor = 2.5;  // clean: 1.70 (joint 1), 1.49 (joint 2)
inline constexpr double kMaxRippleShare = 0.30;     // clean: 0.099 at most over 200 lines
inline constexpr double kMaxRateShare = 0.15;       // clean: 0.040 (joint 1), 0.000
// Near slow speeds, the residual over its floor there: beyond this, and beyond this many times
// the ratio elsewhere. Clean: 2.45 and 1.44 times (joint 1), 1.90 and 1.28 times (joint 2).
inline constexpr double kMaxSlowToFloor = 3.5;
inline constexpr double kMaxSlowOverElsewhere = 2.0;

// The residual's structure on `data` (built with ripple_harmonics > 0) for joint j's six
// parameters of theta.
[[nodiscard]] ResidualStructure residual_structure(const IdentificationData& data, int joint,
                                                   const ThetaVector& theta);

// The floor's recording of `runs` (see above); `period_s` the runs' period.
[[nodiscard]] std::vector<Telemetry> floor_recording(const std::vector<Telemetry>& runs,
                                                     const ThetaVector& theta, double period_s,
                                                     const IdentificationOptions& opt);

// Both joints' residual against the floor, and the warnings.
[[nodiscard]] ResidualCheck check_residual(const std::vector<Telemetry>& runs,
                                           const IdentificationData& data, const ThetaVector& theta,
                                           const IdentificationOptions& opt, const Kinematics& kin);

}  // namespace armctl
