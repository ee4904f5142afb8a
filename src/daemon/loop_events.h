// What the supervisor says of the loop's events (state changes, faults, configurations taken):
// the log lines and systemd's STATUS=, as a function of the event and the last state logged.
#pragma once

#include <string>
#include <vector>

#include "runtime/periodic_loop.h"

namespace armctl {

struct EventLine {
  bool error = false;  // logged as an error (a fault), else as information
  std::string text;
};

struct EventReport {
  std::vector<EventLine> lines;
  std::string notify;  // "STATUS=Running", "STATUS=Fault: hal_read", ...
};

// ev as it is logged; a state is logged when it differs from last_logged (a fault always, with
// the HAL's error after a failed read or write: hal_name, hal_error).
[[nodiscard]] EventReport describe_event(const LoopEvent& ev, LoopState last_logged,
                                         const std::string& hal_name, const std::string& hal_error);

}  // namespace armctl
