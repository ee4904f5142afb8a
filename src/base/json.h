// JSON off the loop thread (it allocates): nlohmann's, with the members of an object kept in
// the order they are added, as every reply, summary and report prints them.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace armctl {

using Json = nlohmann::ordered_json;

// One line of JSON text. A byte that is not UTF-8 (a file name may hold any) is written as
// U+FFFD, so that a reply stays valid JSON instead of dump() throwing in the supervisor.
// Non-finite numbers are written as null.
[[nodiscard]] std::string json_text(const Json& j);

// [a, b]: a joint or Cartesian pair.
[[nodiscard]] Json json_pair(double a, double b);

}  // namespace armctl
