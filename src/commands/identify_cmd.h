// `armctl identify`: fit the model's theta to the rig from its own telemetry. `design` writes an
// excitation trajectory, `fit` identifies theta from runs of it, `validate` checks a theta on a
// run it was not fitted on, `merge` puts a fitted theta into a configuration
// (docs/identification.md).
#pragma once

#include "cli/cli.h"

namespace armctl {

// Adds `identify` and its subcommands to the CLI. Exit status: 0 ok, 2 bad usage or input,
// 1 the data cannot identify the model (the refusal says why) or no feasible design.
cli::Command add_identify_command(CLI::App& parent);

}  // namespace armctl
