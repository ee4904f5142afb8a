// Why a start was refused, as the core publishes it and the supervisor's reply says it.
#pragma once

#include <cstdint>
#include <string>

#include "config/feasibility.h"
#include "runtime/tick_record.h"

namespace armctl {

// Why the last `start` did not move the arm (the loop stays where it was, at 0 V in Ready).
struct StartRefusal {
  enum class Why : std::uint8_t { kNone, kPosture, kApproachPlan, kApproachLimit, kStartOffset };
  Why why = Why::kNone;
  FaultCode posture = FaultCode::kNone;  // kPosture: the limit the measured posture breaks
  Violation approach;                    // kApproachLimit: what the approach would break
  // kStartOffset (run.approach none): the tip's distance from the trajectory's start, and
  // run.max_start_offset_m [m].
  double offset_m = 0.0, max_offset_m = 0.0;
  std::uint32_t count = 0;  // refusals so far
};
// "start refused: ..." for a reply or the log.
[[nodiscard]] std::string describe(const StartRefusal& r);

}  // namespace armctl
