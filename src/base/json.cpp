#include "base/json.h"

namespace armctl {

std::string json_text(const Json& j) {
  return j.dump(-1, ' ', false, Json::error_handler_t::replace);
}

Json json_pair(double a, double b) { return Json::array({a, b}); }

}  // namespace armctl
