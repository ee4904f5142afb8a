#include "daemon/commands.h"

namespace armctl {

CommandCheck check_command(RequestCommand cmd, LoopState s) {
  if (cmd == RequestCommand::kStart) {
    if (s != LoopState::kReady && s != LoopState::kHolding) {
      return {Command::kNone, std::string("cannot start in state ") + to_string(s) +
                                  (s == LoopState::kFault ? " (clear-fault first)" : "")};
    }
    return {Command::kStart, std::nullopt};
  }
  if (cmd == RequestCommand::kStop) {
    if (s != LoopState::kRunning && s != LoopState::kApproaching) {
      return {Command::kNone, std::string("nothing to stop in state ") + to_string(s) +
                                  (s == LoopState::kHolding ? " (release ramps to 0 V)" : "")};
    }
    return {Command::kStop, std::nullopt};
  }
  if (cmd == RequestCommand::kRelease) {
    if (!driven(s) || s == LoopState::kReleasing) {
      return {Command::kNone, std::string("nothing to release in state ") + to_string(s)};
    }
    return {Command::kRelease, std::nullopt};
  }
  if (cmd == RequestCommand::kClearFault) {
    if (s != LoopState::kFault) return {Command::kNone, "no fault to clear"};
    return {Command::kClearFault, std::nullopt};
  }
  return {};
}

}  // namespace armctl
