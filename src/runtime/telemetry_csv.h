// The telemetry CSV format, shared by `armctl simulate --telemetry` and the daemon's writer.
// Columns are documented in the README ("Telemetry columns").
#pragma once

#include <cstddef>
#include <cstdio>

#include "runtime/tick_record.h"

namespace armctl {

// A row is at most this long (27 numeric columns of at most 24 characters, two timing
// columns, the state's name), newline included.
inline constexpr std::size_t kCsvRowMaxBytes = 1024;

void write_csv_header(std::FILE* f, bool with_timing);
// The header's length in bytes, newline included.
[[nodiscard]] std::size_t csv_header_bytes(bool with_timing);
// Formats one row, newline included, into buf (capacity kCsvRowMaxBytes); returns its length.
std::size_t format_csv_row(char* buf, const TickRecord& r, bool with_timing);
void write_csv_row(std::FILE* f, const TickRecord& r, bool with_timing);

}  // namespace armctl
