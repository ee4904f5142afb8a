// The files armctld writes besides telemetry: the summary (--summary) and what goes beside a
// black box (its status and config), and where the black boxes go.
#pragma once

#include <string>

namespace armctl {

// Writes text to path (create_new: never over an existing file), every step checked, the
// close too: a full disk shows at the flush, not at the write. "" or what failed (strerror).
[[nodiscard]] std::string write_whole_file(const std::string& path, const std::string& text,
                                           bool create_new);

// The black boxes' directory: blackbox.dir if set, else the first of systemd's
// StateDirectory= (state_directory, "A:B" lists several; /var/lib/armctl), else /tmp.
// state_directory may be null (the variable unset).
[[nodiscard]] std::string black_box_dir(const std::string& configured, const char* state_directory);

}  // namespace armctl
