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

}  // namespace armctl
