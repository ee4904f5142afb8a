#include "analysis/telemetry_read.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <ext/stdio_filebuf.h>
#include <fstream>
#include <stdexcept>
#include <string_view>
#include <type_traits>
#include <variant>  // std::holds_alternative

#include "analysis/errors.h"
#include "base/numbers.h"
#include "base/text.h"
#include "config/input_file.h"
#include "runtime/telemetry_columns.h"

namespace armctl {

namespace {

constexpr float kMaxTiming_us = 1e9f;  // |wake_latency_us|, |exec_us| accepted [us]

// Tick order is checked as soon as the tick is read, before the row's other cells.
constexpr std::size_t kTickColumn = telemetry_column_index("tick");
// The timing columns, and only they, are float fields: the range check of float cells is theirs.
static_assert(std::ranges::all_of(kTelemetryColumns, [](const TelemetryColumn& c) {
  return (c.presence == ColumnPresence::kTiming) ==
         std::holds_alternative<float TickRecord::*>(c.field);
}));

// A cell as a number: spaces before it, spaces or a '\r' after it; inf and nan are a double's
// or a float's values like any other (the timing columns check their range themselves).
template <typename T>
bool parse_cell(std::string_view cell, T& v) {
  const NumberText r = read_number(trim_back(trim_front(cell, " "), " \r"), v);
  return r == NumberText::kOk || r == NumberText::kNotFinite;
}

// Where each column of the table is in the header, -1 if absent.
using ColumnPositions = std::array<int, kTelemetryColumnCount>;

// Finds each column of the table in this header (the first cell of its name): a required column
// must be there (the first missing one, in the table's order, is named); the timing columns are
// read only if they all are (has_timing).
ColumnPositions locate_columns(const std::vector<std::string_view>& header, const std::string& path,
                               bool& has_timing) {
  ColumnPositions position{};
  has_timing = true;
  for (std::size_t i = 0; i < kTelemetryColumnCount; ++i) {
    const TelemetryColumn& c = kTelemetryColumns[i];
    const auto found = std::find(header.begin(), header.end(), c.name);
    position[i] = found == header.end() ? -1 : static_cast<int>(found - header.begin());
    if (position[i] >= 0) continue;
    if (c.presence == ColumnPresence::kRequired) {
      throw AnalysisError(path + ": not an armctl telemetry file: no column '" +
                          std::string(c.name) + "' in the header");
    }
    if (c.presence == ColumnPresence::kTiming) has_timing = false;
  }
  if (!has_timing) {
    for (std::size_t i = 0; i < kTelemetryColumnCount; ++i) {
      if (kTelemetryColumns[i].presence == ColumnPresence::kTiming) position[i] = -1;
    }
  }
  return position;
}

// The error of one data line, named "path:line: what".
struct LineError {
  const std::string& path;
  std::size_t lineno;
  AnalysisError operator()(const std::string& what) const {
    std::string msg = path;
    msg += ":" + std::to_string(lineno) + ": ";
    msg += what;
    return AnalysisError(msg);
  }
};

// The cell of column c into its field of r, read as its type is written.
void read_cell(const TelemetryColumn& c, std::string_view cell, TickRecord& r,
               const LineError& bad) {
  const auto column_error = [&](const std::string& what) {
    return bad("column " + std::string(c.name) + ": " + what);
  };
  const auto not_a_number = [&] {
    return column_error("not a number: '" + std::string(cell) + "'");
  };
  visit_field(c.field, [&](auto field) {
    using Field = decltype(field);
    if constexpr (std::is_same_v<Field, PairElement>) {
      if (!parse_cell(cell, (r.*field.pair)[field.index])) throw not_a_number();
    } else if constexpr (std::is_same_v<Field, LoopState TickRecord::*>) {
      if (!parse_loop_state(cell, r.*field)) {
        throw column_error("unknown state '" + std::string(cell) + "'");
      }
    } else if constexpr (std::is_same_v<Field, FaultCode TickRecord::*>) {
      int code = 0;
      if (!parse_cell(cell, code)) throw not_a_number();
      // A code the enum does not name (or 256, which would wrap to "none") is not an
      // armctl row.
      if (code < 0 || code > 255 ||
          std::string_view(to_string(static_cast<FaultCode>(code))) == "unknown") {
        throw column_error("unknown fault code " + std::to_string(code));
      }
      r.*field = static_cast<FaultCode>(code);
    } else if constexpr (std::is_same_v<Field, bool TickRecord::*>) {
      int flag = 0;  // written 0 or 1; any other integer reads as true
      if (!parse_cell(cell, flag)) throw not_a_number();
      r.*field = flag != 0;
    } else if constexpr (std::is_same_v<Field, float TickRecord::*>) {
      // The timing columns (the only float fields: see the static_assert above). The
      // daemon measures both from clock readings, so they are finite; beyond 1000 s
      // they are not a measurement either, and the timing histograms sum them in int64
      // [ns]: a few rows of 1e15 us would overflow that sum.
      float& v = r.*field;
      if (!parse_cell(cell, v)) throw not_a_number();
      if (!(std::abs(v) <= kMaxTiming_us)) {
        throw column_error("not a time in [-1e9, 1e9] us: " + std::to_string(v));
      }
    } else {  // the integers and the doubles, as they are
      if (!parse_cell(cell, r.*field)) throw not_a_number();
    }
  });
}

// The data rows after the header, one at a time into t.rows.
class RowReader {
 public:
  RowReader(Telemetry& t, const ColumnPositions& position, std::size_t ncols)
      : t_(t), position_(position), ncols_(ncols) {}

  // One data row; throws naming the line.
  void parse_row(std::string& row, std::size_t lineno) {
    if (!row.empty() && row.back() == '\r') row.pop_back();
    if (row.empty()) return;
    split(row, ',', cells_);
    const LineError bad{t_.path, lineno};
    if (cells_.size() != ncols_) {
      throw bad("expected " + std::to_string(ncols_) + " columns, got " +
                std::to_string(cells_.size()));
    }
    TickRecord r;  // a column the file lacks keeps its default
    // The cells are read in the table's order, so a row with several bad ones is refused naming
    // the first.
    for (std::size_t i = 0; i < kTelemetryColumnCount; ++i) {
      if (position_[i] < 0) continue;
      read_cell(kTelemetryColumns[i], cells_[static_cast<std::size_t>(position_[i])], r, bad);
      if (i == kTickColumn) check_tick_order(r.tick, bad);
    }
    t_.rows.push_back(r);
    t_.row_lines.push_back(lineno);
  }

 private:
  // Rows follow the loop's ticks: a tick not after the one before is a file put together
  // wrongly (reversed, duplicated), whose figures would mean nothing.
  void check_tick_order(unsigned long long tick, const LineError& bad) {
    if (!t_.rows.empty() && tick <= previous_tick_) {
      throw bad("tick " + std::to_string(tick) + " is not after the previous row's tick " +
                std::to_string(previous_tick_));
    }
    previous_tick_ = tick;
  }

  Telemetry& t_;
  const ColumnPositions& position_;
  std::size_t ncols_;
  std::vector<std::string_view> cells_;
  unsigned long long previous_tick_ = 0;
};

}  // namespace

bool parse_loop_state(std::string_view text, LoopState& s) noexcept {
  for (const LoopState c :
       {LoopState::kReady, LoopState::kApproaching, LoopState::kRunning, LoopState::kStopping,
        LoopState::kHolding, LoopState::kReleasing, LoopState::kFault}) {
    if (text == to_string(c)) {
      s = c;
      return true;
    }
  }
  return false;
}

Telemetry read_telemetry_csv(const std::string& path) {
  // Only a regular file, opened without blocking (a FIFO or a device would hang or never end).
  InputFile f(path, "telemetry");
  if (!f.ok()) throw AnalysisError(f.error());
  __gnu_cxx::stdio_filebuf<char> buf(f.release(), std::ios::in);  // closes the descriptor
  std::istream in(&buf);
  return parse_telemetry_csv(in, path);
}

Telemetry parse_telemetry_csv(std::istream& in, const std::string& path) {
  Telemetry t;
  t.path = path;
  std::string line;
  if (!std::getline(in, line)) throw AnalysisError(path + ": empty file, expected a header");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  std::vector<std::string_view> header;
  split(line, ',', header);
  const ColumnPositions position = locate_columns(header, path, t.has_timing);
  t.has_tracking = std::find(header.begin(), header.end(), "etrack") != header.end();
  t.has_joint_angles = std::find(header.begin(), header.end(), "q1") != header.end() &&
                       std::find(header.begin(), header.end(), "q2") != header.end();
  RowReader rows(t, position, header.size());
  std::size_t lineno = 1;
  // The column indices are all known now; `header` may point into the next line.
  while (std::getline(in, line)) {
    ++lineno;
    // getline() reached the end without a '\n': this line may be a row cut short.
    const bool unterminated = in.eof();
    try {
      rows.parse_row(line, lineno);
    } catch (const std::runtime_error& e) {
      if (!unterminated) throw;
      t.warnings.push_back(std::string(e.what()) +
                           " (the last row, cut short: ignored, the rows before it are used)");
    }
  }
  return t;
}

}  // namespace armctl
