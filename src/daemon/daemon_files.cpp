#include "daemon/daemon_files.h"

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace armctl {

std::string write_whole_file(const std::string& path, const std::string& text, bool create_new) {
  errno = 0;
  std::FILE* f = std::fopen(path.c_str(), create_new ? "wx" : "w");
  const bool written = f != nullptr && std::fputs(text.c_str(), f) >= 0 && std::fflush(f) == 0 &&
                       std::ferror(f) == 0;
  const int write_errno = errno;
  const bool closed = f != nullptr && std::fclose(f) == 0;
  if (written && closed) return "";
  return std::strerror(write_errno != 0 ? write_errno : (errno != 0 ? errno : EIO));
}

std::string black_box_dir(const std::string& configured, const char* state_directory) {
  if (!configured.empty()) return configured;
  return state_directory != nullptr && *state_directory != '\0'
             ? std::string(state_directory).substr(0, std::string(state_directory).find(':'))
             : "/tmp";
}

}  // namespace armctl
