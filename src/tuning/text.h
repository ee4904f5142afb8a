// The tuning room's text forms: a pair of gains as "[a, b]" and a number of a --grid list or a
// fragment (src/base/numbers.h's strict number, blanks around it allowed).
#pragma once

#include <string>
#include <string_view>

#include "base/numbers.h"
#include "base/text.h"
#include "model/rig_params.h"

namespace armctl::tuning_text {

// "[a, b]", each the shortest text that reads back as the same double (so that a fragment
// reproduces the run exactly).
inline std::string pair_text(const Vec2& v) {
  return "[" + shortest_text(v(0)) + ", " + shortest_text(v(1)) + "]";
}

// A finite number, blanks around it allowed.
inline bool parse_double(std::string_view text, double& v) { return parse_number(trim(text), v); }

}  // namespace armctl::tuning_text
