#include "daemon/daemon_files.h"

#include <unistd.h>

#include <cstdlib>
#include <memory>
#include <string_view>

namespace armctl {

std::string absolute_path(const std::string& path, const std::string& cwd) {
  if (path.empty() || path.front() == '/') return path;
  std::string_view rest(path);
  while (rest.substr(0, 2) == "./") {
    rest.remove_prefix(2);
    while (!rest.empty() && rest.front() == '/') rest.remove_prefix(1);
  }
  std::string out = cwd;
  if (out.empty() || out.back() != '/') out += '/';
  return out += rest;
}

std::string absolute_path(const std::string& path) {
  if (!path.empty() && path.front() == '/') return path;
  std::unique_ptr<char, decltype(&std::free)> cwd(getcwd(nullptr, 0), &std::free);
  return cwd ? absolute_path(path, cwd.get()) : std::string();
}

std::string black_box_dir(const std::string& configured, const char* state_directory) {
  if (!configured.empty()) return configured;
  return state_directory != nullptr && *state_directory != '\0'
             ? std::string(state_directory).substr(0, std::string(state_directory).find(':'))
             : "/tmp";
}

}  // namespace armctl
