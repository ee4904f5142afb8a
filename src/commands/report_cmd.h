// `armctl report`: figures and tables from telemetry files.
#pragma once

#include "cli/cli.h"

namespace armctl {

// Adds `report` to the CLI. Exit status: 0 ok, 2 bad input, 1 gnuplot failed.
cli::Command add_report_command(CLI::App& parent);

}  // namespace armctl
