// `armctl stream`: subscribes to the daemon's telemetry stream (docs/live-scope.md) and prints
// its lines, or sends them to PlotJuggler as UDP datagrams (--udp HOST:PORT).
#pragma once

#include "cli/cli.h"

namespace armctl {

// Adds stream to the CLI. Exit status: 0 ended (signal, --duration, the daemon's end or close),
// 1 the daemon refused the subscription, 2 usage or connection errors.
cli::Command add_stream_command(CLI::App& parent);

}  // namespace armctl
