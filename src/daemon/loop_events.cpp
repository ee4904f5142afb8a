#include "daemon/loop_events.h"

namespace armctl {

EventReport describe_event(const LoopEvent& ev, LoopState last_logged, const std::string& hal_name,
                           const std::string& hal_error) {
  EventReport out;
  const std::string tick = "tick " + std::to_string(ev.tick) + ": ";
  if (ev.config_applied) {
    out.lines.push_back(
        {false, tick + "configuration version " + std::to_string(ev.config_version) + " in force"});
  }
  if (ev.state == LoopState::kFault) {
    out.lines.push_back({true, tick + "FAULT: " + to_string(ev.fault) +
                                   "; outputs at 0 V, latched until clear-fault"});
    if (ev.fault == FaultCode::kHalRead || ev.fault == FaultCode::kHalWrite) {
      out.lines.push_back({true, "HAL " + hal_name + ": " + hal_error});
    }
  } else if (ev.state != last_logged) {
    out.lines.push_back({false, tick + "state " + to_string(ev.state)});
  }
  out.notify = std::string("STATUS=") + to_string(ev.state) +
               (ev.state == LoopState::kFault ? std::string(": ") + to_string(ev.fault) : "");
  return out;
}

}  // namespace armctl
