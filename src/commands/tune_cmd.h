// `armctl tune`: an offline gain search on the simulated plant, and the merge of its best gains
// into a configuration.
#pragma once

#include "cli/cli.h"

namespace armctl {

// Adds `tune` to the CLI. Exit status: 0 ok, 2 bad input, 1 every gain set was rejected.
cli::Command add_tune_command(CLI::App& parent);

}  // namespace armctl
