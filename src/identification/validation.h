// Validation of an identified theta on a run it was not fitted on:
//  - the voltages the model predicts along the measured motion against the measured u, both
//    through the fit's filter (identification/dataset.h), as a normalised RMS error per joint:
//    rms(F u - phi theta) / rms(F u);
//  - a re-simulation of the run: the run's configuration (controller, gains, model, trajectory)
//    on a simulated arm whose theta is the identified one, from the run's first posture, and
//    its contouring error against the recorded one, tick for tick on the trajectory's clock.
#pragma once

#include <array>
#include <string>

#include "config/config.h"
#include "identification/dataset.h"

namespace armctl {

struct Validation {
  std::array<double, 2> voltage_nrmse{};  // per joint, of the filtered voltages
  std::array<double, 2> fu_rms_V{};
  std::size_t voltage_rows = 0;
  // The contouring error after settle_s of the trajectory's clock (Running only) [m].
  double recorded_contour_rms_m = 0.0, simulated_contour_rms_m = 0.0;
  double recorded_contour_pp_m = 0.0, simulated_contour_pp_m = 0.0;
  double contour_difference_rms_m = 0.0;  // rms of recorded minus simulated, tick for tick
  std::size_t ticks_compared = 0;
  double compared_s = 0.0;   // trajectory time compared [s]
  std::string resimulation;  // "" or why the re-simulation stopped short (a fault, a refusal)
};

// `cfg`: the configuration the run was recorded with; `twin_theta`: the simulated arm's theta
// (the identified one). Throws IdentifyError if the run cannot be used (build_equations'
// refusals, no Running ticks after settle_s).
[[nodiscard]] Validation validate_run(const Config& cfg, const ThetaVector& twin_theta,
                                      const Telemetry& run, const IdentificationOptions& opt,
                                      double settle_s);

}  // namespace armctl
