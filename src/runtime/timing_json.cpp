#include "runtime/timing_json.h"

namespace armctl {

Json timing_json(const TimingSummary& s) {
  return Json{{"min", s.min_us},   {"mean", s.mean_us}, {"p50", s.p50_us},     {"p99", s.p99_us},
              {"p999", s.p999_us}, {"max", s.max_us},   {"samples", s.samples}};
}

}  // namespace armctl
