#include "protocol/json.h"

#include "runtime/histogram.h"

namespace armctl {

std::string json_text(const Json& j) {
  return j.dump(-1, ' ', false, Json::error_handler_t::replace);
}

Json json_pair(double a, double b) { return Json::array({a, b}); }

Json timing_json(const TimingSummary& s) {
  return Json{{"min", s.min_us},   {"mean", s.mean_us}, {"p50", s.p50_us},     {"p99", s.p99_us},
              {"p999", s.p999_us}, {"max", s.max_us},   {"samples", s.samples}};
}

}  // namespace armctl
