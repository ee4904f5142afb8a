// `armctl status|start|stop|release|clear-fault|reload`: the client of the daemon's control socket.
#pragma once

#include <string>
#include <vector>

#include "cli/cli.h"

namespace armctl {

// Adds status, start, stop, release, clear-fault and reload to the CLI. Exit status: 0 ok, 1 the
// daemon refused, 2 usage or connection errors.
std::vector<cli::Command> add_client_commands(CLI::App& parent);

}  // namespace armctl
