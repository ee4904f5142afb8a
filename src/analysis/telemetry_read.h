// Reading a telemetry CSV back (the format of runtime/telemetry_csv.cpp, written by
// `armctl simulate --telemetry` and by armctld): one TickRecord per row, so that the figures of
// merit are computed by the very code the simulation uses (ContourStats).
#pragma once

#include <istream>
#include <string>
#include <vector>

#include "runtime/tick_record.h"

namespace armctl {

struct Telemetry {
  std::string path;
  bool has_timing = false;    // the daemon's wake_latency_us and exec_us columns are present
  bool has_tracking = false;  // the etrack column is (files written before it was added lack it)
  bool has_joint_angles = false;  // q1 and q2 are (identification needs them)
  std::vector<TickRecord> rows;
  // Each row's line in the file (the header is line 1), for errors about a row found later;
  // empty for rows that did not come from a file.
  std::vector<std::size_t> row_lines;
  // What was read but not used, for the caller to show: a last row cut short (a crash or a
  // full disk while writing it, no '\n' after it) is dropped with a warning.
  std::vector<std::string> warnings;
};

// Columns are found by name and read as runtime/telemetry_columns.h describes them; a column
// the table does not know is ignored, an optional one that is absent leaves its field at its
// default, and the timing columns are read only if both are there.
// Throws AnalysisError naming the file (and line) if it cannot be read (or is not a
// regular file), lacks a required column (tick, t, state, y1, y2, yd1, yd2, u1, u2, ec) or has
// a malformed row: a wrong number of cells, a cell that is not a number, an unknown state or
// fault code, a timing value (wake_latency_us, exec_us) that is not finite or beyond 1e9 us,
// or a tick that is not after the previous row's (reversed or duplicated rows); of a row's bad
// cells, the first in the table's order is named. The last row alone may be cut short: see
// Telemetry::warnings.
[[nodiscard]] Telemetry read_telemetry_csv(const std::string& path);

// The same from a stream already open (what read_telemetry_csv does once the file is open);
// `path` only names the source in the errors and in the result. The fuzzer's entry point.
[[nodiscard]] Telemetry parse_telemetry_csv(std::istream& in, const std::string& path);

// "Ready", "Running", ... back to the enum; false if unknown.
[[nodiscard]] bool parse_loop_state(std::string_view text, LoopState& s) noexcept;

}  // namespace armctl
