// `armctl report RUN.csv [RUN2.csv ...] --out DIR`: the paper's figures (Figs. 3-9) and the
// figures of merit of telemetry written by `armctl simulate --telemetry` or armctld, as PNGs
// drawn by gnuplot (pngcairo) plus report.md and report.json.
#pragma once

#include <string>
#include <vector>

namespace armctl {

// Exit status: 0 ok, 2 bad input (UsageError), 1 gnuplot missing or failed (the metrics files
// are written before the figures, so they exist even then).
int report_main(const std::vector<std::string>& args);

// "WxH" -> width, height in pixels (each 100..10000); false if malformed.
[[nodiscard]] bool parse_size(const std::string& text, int& width, int& height);

// A string safe as a file-name stem: [A-Za-z0-9._-], anything else becomes '-'.
[[nodiscard]] std::string file_safe_label(const std::string& text);

}  // namespace armctl
