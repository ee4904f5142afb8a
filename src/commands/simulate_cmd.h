// `armctl simulate` and `armctl compare`: offline studies on the simulated rig.
#pragma once

#include "cli/cli.h"

namespace armctl {

// Each adds its subcommand to the CLI. The command's exit status: 0 ok, 2 bad input, 1 a run
// that faulted (simulate).
cli::Command add_simulate_command(CLI::App& parent);
cli::Command add_compare_command(CLI::App& parent);

}  // namespace armctl
