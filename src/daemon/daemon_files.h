// Where armctld's black boxes go. (The summary and the files beside a black box are written
// with config/output_file.h.)
#pragma once

#include <string>

namespace armctl {

// path as an absolute path: as it is if it begins with '/', else cwd/path (leading "./" dropped).
// Lexical: symlinks are not resolved, so that the name watched and reported is the one given.
// "" for an empty path. The daemon keeps every configuration path so, made once, because its
// clients read config_file from their own working directories.
[[nodiscard]] std::string absolute_path(const std::string& path, const std::string& cwd);
// The same against this process's working directory; "" if getcwd(3) fails.
[[nodiscard]] std::string absolute_path(const std::string& path);

// The black boxes' directory: blackbox.dir if set, else the first of systemd's
// StateDirectory= (state_directory, "A:B" lists several; /var/lib/armctl), else /tmp.
// state_directory may be null (the variable unset).
[[nodiscard]] std::string black_box_dir(const std::string& configured, const char* state_directory);

}  // namespace armctl
