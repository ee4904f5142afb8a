// INTERIM declaration; the trajectory kinds' branch brings the real file.
#pragma once
#include <string>
#include <string_view>
#include <vector>

#include "model/trajectory.h"

namespace armctl {
bool parse_trajectory_csv(std::string_view text, std::vector<TrajectorySample>& out,
                          std::string& error);
}  // namespace armctl
