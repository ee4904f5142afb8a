// `armctl scope`: a web page that shows the arm live (tip path, errors, voltages, timing, state,
// gains) from the daemon's telemetry stream and status, with start, stop, release, clear-fault
// and a gains editor behind a token. A separate process: the daemon serves no HTTP.
#pragma once

#include "cli/cli.h"

namespace armctl {

[[nodiscard]] cli::Command add_scope_command(CLI::App& parent);

}  // namespace armctl
