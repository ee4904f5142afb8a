#include "daemon/daemon_files.h"

namespace armctl {

std::string black_box_dir(const std::string& configured, const char* state_directory) {
  if (!configured.empty()) return configured;
  return state_directory != nullptr && *state_directory != '\0'
             ? std::string(state_directory).substr(0, std::string(state_directory).find(':'))
             : "/tmp";
}

}  // namespace armctl
