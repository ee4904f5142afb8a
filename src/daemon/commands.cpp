#include "daemon/commands.h"

namespace armctl {

CommandCheck check_command(const std::string& cmd, LoopState s) {
  if (cmd == "start") {
    if (s != LoopState::kReady) {
      return {Command::kNone, std::string("cannot start in state ") + to_string(s) +
                                  (s == LoopState::kFault ? " (clear-fault first)" : "")};
    }
    return {Command::kStart, ""};
  }
  if (cmd == "stop") {
    if (s != LoopState::kRunning) {
      return {Command::kNone, std::string("nothing to stop in state ") + to_string(s)};
    }
    return {Command::kStop, ""};
  }
  if (cmd == "clear-fault") {
    if (s != LoopState::kFault) return {Command::kNone, "no fault to clear"};
    return {Command::kClearFault, ""};
  }
  return {};
}

}  // namespace armctl
