// The control protocol's commands to the loop (start, stop, release, clear-fault): which Command
// each is, and whether the loop's state allows it now.
#pragma once

#include <optional>
#include <string>

#include "protocol/protocol.h"
#include "runtime/control_core.h"

namespace armctl {

struct CommandCheck {
  Command command = Command::kNone;    // kNone: not a command to the loop
  std::optional<std::string> refusal;  // nullopt: allowed (else the reply's error)
};

// start from Ready or Holding; stop from Approaching or Running (then Holding); release from
// Holding (the ramp to 0 V), or from Approaching, Running or Stopping (the controlled stop
// first); clear-fault from Fault; any other request (status, reload, subscribe) is kNone.
[[nodiscard]] CommandCheck check_command(RequestCommand cmd, LoopState s);

}  // namespace armctl
