// The telemetry CSV format, shared by `armctl simulate --telemetry` and the daemon's writer.
// Columns are documented in the README ("Telemetry columns").
#pragma once

#include <cstdio>

#include "runtime/tick_record.h"

namespace armctl {

void write_csv_header(std::FILE* f, bool with_timing);
void write_csv_row(std::FILE* f, const TickRecord& r, bool with_timing);

}  // namespace armctl
