// INTERIM; the trajectory kinds' branch brings the real reader.
#include "config/trajectory_file.h"

namespace armctl {
bool parse_trajectory_csv(std::string_view, std::vector<TrajectorySample>&, std::string& error) {
  error = "trajectory files are not read yet";
  return false;
}
}  // namespace armctl
