// Where armctld's black boxes go. (The summary and the files beside a black box are written
// with config/output_file.h.)
#pragma once

#include <string>

namespace armctl {

// The black boxes' directory: blackbox.dir if set, else the first of systemd's
// StateDirectory= (state_directory, "A:B" lists several; /var/lib/armctl), else /tmp.
// state_directory may be null (the variable unset).
[[nodiscard]] std::string black_box_dir(const std::string& configured, const char* state_directory);

}  // namespace armctl
