// The telemetry CSV format, shared by `armctl simulate --telemetry` and the daemon's writer.
// Its columns are those of runtime/telemetry_columns.h, documented in the README ("Telemetry
// columns").
#pragma once

#include <cstddef>
#include <cstdio>
#include <string>

#include "base/unique_fd.h"
#include "runtime/tick_record.h"

namespace armctl {

// A row is at most this long, newline included. The longest row there is takes under 800
// bytes (-DBL_MAX in every double: 317 characters in t at %.6f; test_telemetry_columns.cpp).
inline constexpr std::size_t kCsvRowMaxBytes = 1024;

void write_csv_header(std::FILE* f, bool with_timing);
// The header's length in bytes, newline included.
[[nodiscard]] std::size_t csv_header_bytes(bool with_timing);
// Formats one row, newline included, into buf (capacity kCsvRowMaxBytes); returns its length.
// The telemetry writer's thread calls it for every row: it neither allocates nor throws.
std::size_t format_csv_row(char* buf, const TickRecord& r, bool with_timing) noexcept;
void write_csv_row(std::FILE* f, const TickRecord& r, bool with_timing);

// Where telemetry goes, opened without ever blocking: a new regular file (a previous run's
// telemetry at the name is removed first, never truncated through a hard link), or a FIFO or a
// device as it is (non-blocking; a FIFO needs its reader already there). A symlink at the name
// is refused, never followed. A regular file that is there and holds anything but armctl
// telemetry (its first line is not our header: a config file given by mistake) is refused,
// never overwritten.
struct TelemetrySink {
  UniqueFd fd;           // invalid: see error
  bool regular = false;  // a regular file (rotated, cut back on failure); else a stream
  std::string error;     // "PATH: ...", naming what was wrong
};
[[nodiscard]] TelemetrySink open_telemetry_sink(const std::string& path);
// True if the regular file at path is empty or starts with the telemetry header (a previous
// run's CSV, safe to move aside or overwrite); false for anything else (or unreadable).
[[nodiscard]] bool is_telemetry_or_empty(const std::string& path);

}  // namespace armctl
