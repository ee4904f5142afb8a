#include "runtime/start_refusal.h"

#include <cstdio>

namespace armctl {

std::string describe(const StartRefusal& r) {
  switch (r.why) {
    case StartRefusal::Why::kNone:
      return "";
    case StartRefusal::Why::kPosture:
      return std::string("start refused: the posture breaks a limit (") + to_string(r.posture) +
             "); move the arm within the limits by hand first";
    case StartRefusal::Why::kApproachPlan:
      return "start refused: no approach within approach.max_duration_s meets "
             "approach.max_speed_mps "
             "and approach.max_accel_mps2";
    case StartRefusal::Why::kApproachLimit:
      return "start refused: approach: " + describe(r.approach);
    case StartRefusal::Why::kStartOffset: {
      char buf[256];
      std::snprintf(buf, sizeof buf,
                    "start refused: the tip is %.1f mm from the trajectory's start, over "
                    "run.max_start_offset_m = %.1f mm with run.approach: none (the reference "
                    "would step there at once); use run.approach: smooth to move there first",
                    r.offset_m * 1e3, r.max_offset_m * 1e3);
      return buf;
    }
  }
  return "";
}

}  // namespace armctl
