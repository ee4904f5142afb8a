// `armctl tune`: searches controller gains on the simulated rig. Every gain set of a grid (or a
// Latin hypercube over ranges) is simulated in parallel on the nominal plant and, with
// --mismatch m, on plants whose theta is scaled by (1 - m) and (1 + m); sets that saturate the
// D/A (|u_i| >= limits.u_max_V_i anywhere in the run) or fault are rejected with the reason, the
// rest are ranked by their worst-case peak-to-peak contouring error (ties: grid order). The best
// set is written as a YAML fragment, or merged into a copy of a configuration for `armctl
// reload`.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace armctl {

int tune_main(const std::vector<std::string>& args);

}  // namespace armctl
