// The identified theta as YAML: the fragment `armctl identify fit` writes, reading it back
// (`armctl identify merge`, `armctl tune --mismatch-from`), and merging its theta into a
// configuration's text with the comments and layout kept. Errors are IdentifyError.
//
// The fragment:
//   # armctl identify fit: <comment lines>
//   model:
//     theta: [t1, ..., t12]            # Table 1 units, %.6g
//   plant:                             # only with IdentifiedTheta::for_plant
//     theta: [t1, ..., t12]
//   identification:                    # not configuration: the merge leaves it behind
//     theta_std_error: [s1, ..., s12]  # one standard error per theta, same units
//     condition_number: 23.4           # of the column-normalised regressor
//     rows: 4200                       # regressor rows per joint the fit used
//     runs: [run.csv, ...]
//     consistent: true                 # the physical-consistency checks passed
//     warnings: ["..."]                # what they flagged (may be empty)
//     residual_rms_V: [r1, r2]         # per joint, the fit's residual (only when checked)
//     residual_floor_V: [f1, f2]       # what the encoders' resolution explains of it
//     residual_to_floor: [x1, x2]      # r / f
#pragma once

#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include "identification/errors.h"
#include "model/rig_params.h"

namespace armctl {

struct IdentifiedTheta {
  ThetaVector theta{};
  ThetaVector std_error{};
  double condition_number = 0.0;
  std::size_t rows = 0;
  std::vector<std::string> runs;
  bool consistent = true;
  std::vector<std::string> warnings;  // the physical checks', then the residual's
  // Per joint, the residual of F u - phi theta and its floor (identification/residual_check.h);
  // 0 when no residual check was made [V].
  std::array<double, 2> residual_rms_V{};
  std::array<double, 2> residual_floor_V{};
  bool for_plant = false;  // also write plant.theta (the bench's simulated arm)
};

// The fragment's text; `comment` lines go first, each as "# line".
[[nodiscard]] std::string theta_fragment(const IdentifiedTheta& id, const std::string& comment);

// Reads a fragment back; `name` names it in the errors. Requires model.theta (12 positive
// finite numbers) and identification.theta_std_error (12 non-negative finite numbers);
// plant.theta, if there, must equal model.theta or be 12 positive numbers (for_plant is then
// true). The theta must be an arm (model/physical_theta.h), checked here whatever
// identification.consistent says. Throws IdentifyError naming the key and what was wrong.
[[nodiscard]] IdentifiedTheta parse_theta_fragment(const std::string& text,
                                                   const std::string& name);

// The configuration text with model.theta (and plant.theta when `plant`) replaced by theta,
// comments and layout kept: a flow list spread over several lines, a block list, a commented-out
// "# theta: [...]" (a new key is inserted after the section's header, or a new section at the
// end). The result is checked with parse_config() and must carry exactly that theta. Throws
// IdentifyError if it does not (naming why).
[[nodiscard]] std::string merge_theta(const std::string& config_text, const ThetaVector& theta,
                                      bool plant, const std::string& name);

}  // namespace armctl
