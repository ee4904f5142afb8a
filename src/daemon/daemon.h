// armctld: the supervisor around the real-time loop. The main thread is the supervisor
// (signals via signalfd, the control socket, reload, systemd notify and watchdog, logging); the
// loop runs on its own SCHED_FIFO thread; the telemetry writer drains the ring on a third.
#pragma once

#include <string>

namespace armctl {

struct DaemonOptions {
  std::string config_path;
  double duration_s = 0.0;     // > 0: stop safely after this long in Running
  std::string summary_path;    // write the final status JSON here at exit
  std::string telemetry_path;  // overrides telemetry.path
  bool live = false;           // print a status line every second
};

// Returns the process exit status: 0 after a clean stop, 2 on bad configuration or set-up,
// 1 on a fatal runtime error.
int run_daemon(const DaemonOptions& opts);

}  // namespace armctl
