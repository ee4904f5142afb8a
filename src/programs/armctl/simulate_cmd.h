// `armctl simulate` and `armctl compare`: offline studies on the simulated rig.
#pragma once

#include <string>
#include <vector>

namespace armctl {

// Both return the process exit status (0 ok, 2 bad input, 1 a run that faulted).
int simulate_main(const std::vector<std::string>& args);
int compare_main(const std::vector<std::string>& args);

}  // namespace armctl
