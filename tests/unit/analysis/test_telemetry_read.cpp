// The telemetry reader's handling of files written by a run that did not end well: a last row
// cut short is dropped with a warning (the rows before it are used), and rows out of tick
// order are refused naming the line. Which columns a file must have, and the errors that name
// a bad cell.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "analysis/run_metrics.h"
#include "analysis/telemetry_read.h"
#include "runtime/telemetry_csv.h"

namespace armctl {
namespace telemetry_read_test {

std::string csv_of(int rows, const std::string& tail = "") {
  char buf[kCsvRowMaxBytes];
  std::FILE* mem = nullptr;
  char* text = nullptr;
  std::size_t size = 0;
  mem = open_memstream(&text, &size);
  write_csv_header(mem, true);
  for (int k = 0; k < rows; ++k) {
    TickRecord r;
    r.tick = static_cast<std::uint64_t>(k);
    r.state = LoopState::kRunning;
    const std::size_t n = format_csv_row(buf, r, true);
    std::fwrite(buf, 1, n, mem);
  }
  std::fclose(mem);
  std::string out(text, size);
  std::free(text);
  return out + tail;
}

TEST(TelemetryRead, ALastRowCutShortIsDroppedWithAWarning) {
  const std::string whole = csv_of(3);
  // Half of a fourth row, with no newline: what a crash mid-write leaves.
  std::istringstream in(whole + "3,0.003,Runn");
  const Telemetry t = parse_telemetry_csv(in, "run.csv");
  EXPECT_EQ(t.rows.size(), 3u);
  ASSERT_EQ(t.warnings.size(), 1u);
  EXPECT_NE(t.warnings[0].find("run.csv:5: expected"), std::string::npos) << t.warnings[0];
  EXPECT_NE(t.warnings[0].find("the last row, cut short"), std::string::npos);
}

TEST(TelemetryRead, ABadRowThatEndsInANewlineIsStillAnError) {
  std::istringstream in(csv_of(3) + "3,0.003,Runn\n");
  EXPECT_THROW((void)parse_telemetry_csv(in, "run.csv"), std::runtime_error);
  std::istringstream middle(csv_of(1) + "1,0.001,Runn\n" + csv_of(1).substr(csv_of(0).size()));
  EXPECT_THROW((void)parse_telemetry_csv(middle, "run.csv"), std::runtime_error);
}

TEST(TelemetryRead, TicksOutOfOrderAreRefusedNamingTheLine) {
  const std::string header_and_two = csv_of(2);
  const std::string row0 = csv_of(1).substr(csv_of(0).size());  // tick 0 again
  std::istringstream dup(header_and_two + row0);
  try {
    (void)parse_telemetry_csv(dup, "run.csv");
    ADD_FAILURE() << "a duplicated tick was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "run.csv:4: tick 0 is not after the previous row's tick 1");
  }
}

// ---- which columns a file must have, and what a bad cell is called ---------------------------

// A telemetry text as its lines' cells, to take a column out or change a cell.
struct CsvCells {
  std::vector<std::vector<std::string>> lines;  // [0] is the header

  explicit CsvCells(const std::string& text) {
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) {
      std::vector<std::string> cells(1);
      for (const char c : line) {
        if (c == ',') {
          cells.emplace_back();
        } else {
          cells.back() += c;
        }
      }
      lines.push_back(std::move(cells));
    }
  }
  [[nodiscard]] std::size_t index(const std::string& column) const {
    const auto at = std::find(lines[0].begin(), lines[0].end(), column);
    EXPECT_NE(at, lines[0].end()) << "no column " << column;
    return static_cast<std::size_t>(at - lines[0].begin());
  }
  void erase(const std::string& column) {
    const auto i = static_cast<std::ptrdiff_t>(index(column));
    for (std::vector<std::string>& cells : lines) cells.erase(cells.begin() + i);
  }
  void set(std::size_t line, const std::string& column, const std::string& value) {
    lines[line][index(column)] = value;
  }
  [[nodiscard]] std::string text() const {
    std::string out;
    for (const std::vector<std::string>& cells : lines) {
      for (std::size_t i = 0; i < cells.size(); ++i) out += (i > 0 ? "," : "") + cells[i];
      out += '\n';
    }
    return out;
  }
};

std::string error_of(const std::string& csv) {
  std::istringstream in(csv);
  try {
    (void)parse_telemetry_csv(in, "run.csv");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no error)";
}

// The cells a record is written as (with the timing columns).
std::vector<std::string> written_cells(const TickRecord& r) {
  char row[kCsvRowMaxBytes];
  std::string line(row, format_csv_row(row, r, true));
  line.pop_back();  // the newline
  return CsvCells(line).lines[0];
}

TEST(TelemetryRead, AFileWithoutARequiredColumnIsRefusedNamingIt) {
  for (const std::string column :
       {"tick", "t", "state", "y1", "y2", "yd1", "yd2", "u1", "u2", "ec"}) {
    CsvCells csv(csv_of(2));
    csv.erase(column);
    EXPECT_EQ(error_of(csv.text()),
              "run.csv: not an armctl telemetry file: no column '" + column + "' in the header");
  }
}

TEST(TelemetryRead, AnyOtherColumnMayBeMissingAndLeavesItsFieldAtItsDefault) {
  const std::vector<std::string> defaults = written_cells(TickRecord{});
  for (const std::string column : {"fault",
                                   "config_version",
                                   "config_applied",
                                   "q1",
                                   "q2",
                                   "ec_true",
                                   "det_j",
                                   "omega_d1",
                                   "omega_d2",
                                   "theta1",
                                   "theta2",
                                   "xi1",
                                   "xi2",
                                   "qd1",
                                   "qd2",
                                   "qdot_est1",
                                   "qdot_est2",
                                   "etrack",
                                   "wake_latency_us",
                                   "exec_us"}) {
    const bool timing = column == "wake_latency_us" || column == "exec_us";
    // Where the row holds other than the default, and the default is expected once the column
    // is gone: the column, or both timing columns (without both, neither is read).
    const std::vector<std::string> affected =
        timing ? std::vector<std::string>{"wake_latency_us", "exec_us"}
               : std::vector<std::string>{column};
    CsvCells csv(csv_of(1));
    for (const std::string& c : affected) csv.set(1, c, "1");
    std::istringstream whole(csv.text());
    std::vector<std::string> want = written_cells(parse_telemetry_csv(whole, "run.csv").rows.at(0));
    for (const std::string& c : affected) {
      ASSERT_NE(want[csv.index(c)], defaults[csv.index(c)]) << c;
      want[csv.index(c)] = defaults[csv.index(c)];
    }
    csv.erase(column);
    std::istringstream in(csv.text());
    const Telemetry t = parse_telemetry_csv(in, "run.csv");
    EXPECT_EQ(t.has_timing, !timing) << column;
    EXPECT_EQ(t.has_tracking, column != std::string("etrack")) << column;
    ASSERT_EQ(t.rows.size(), 1u) << column;
    EXPECT_EQ(written_cells(t.rows[0]), want) << "without " << column;
  }
}

// A file written before the etrack column existed: its tracking error is unknown (NaN, "n/a" in
// the report), not the 0 its rows were read with.
TEST(TelemetryRead, WithoutTheEtrackColumnTheTrackingErrorIsUnknownNotZero) {
  CsvCells csv(csv_of(3));
  for (std::size_t line = 1; line <= 3; ++line) csv.set(line, "etrack", "0.002");
  RunMetricsOptions opt;
  opt.settle_s = 0.0;
  std::istringstream with(csv.text());
  const Telemetry t = parse_telemetry_csv(with, "run.csv");
  ASSERT_TRUE(t.has_tracking);
  opt.tracking_column = t.has_tracking;
  EXPECT_DOUBLE_EQ(compute_run_metrics(t.rows, opt).track_max_m, 0.002);
  csv.erase("etrack");
  std::istringstream without(csv.text());
  const Telemetry old = parse_telemetry_csv(without, "run.csv");
  ASSERT_FALSE(old.has_tracking);
  opt.tracking_column = old.has_tracking;
  const RunMetrics m = compute_run_metrics(old.rows, opt);
  EXPECT_TRUE(std::isnan(m.track_max_m)) << m.track_max_m;
  EXPECT_TRUE(std::isnan(m.track_rms_m)) << m.track_rms_m;
  EXPECT_EQ(m.contour_samples, 3u) << "the other figures are computed as before";
}

TEST(TelemetryRead, ALoneTimingColumnIsNotRead) {
  CsvCells csv(csv_of(2));
  csv.erase("wake_latency_us");
  csv.set(2, "exec_us", "x");  // not even parsed
  std::istringstream in(csv.text());
  const Telemetry t = parse_telemetry_csv(in, "run.csv");
  EXPECT_FALSE(t.has_timing);
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[1].exec_us, 0.0f);
}

TEST(TelemetryRead, ABadCellIsRefusedNamingTheLineTheColumnAndWhatWasExpected) {
  struct Case {
    const char* column;
    const char* cell;
    const char* error;  // after "run.csv:3: "
  };
  const Case cases[] = {
      {"tick", "x", "column tick: not a number: 'x'"},
      {"tick", "-1", "column tick: not a number: '-1'"},
      {"tick", "0", "tick 0 is not after the previous row's tick 0"},
      {"t", "1.0.0", "column t: not a number: '1.0.0'"},
      {"state", "Runn", "column state: unknown state 'Runn'"},
      {"state", "running", "column state: unknown state 'running'"},
      {"fault", "99", "column fault: unknown fault code 99"},
      {"fault", "256", "column fault: unknown fault code 256"},
      {"fault", "-1", "column fault: unknown fault code -1"},
      {"fault", "one", "column fault: not a number: 'one'"},
      {"config_version", "-1", "column config_version: not a number: '-1'"},
      {"config_version", "4294967296", "column config_version: not a number: '4294967296'"},
      {"config_applied", "yes", "column config_applied: not a number: 'yes'"},
      {"q2", "", "column q2: not a number: ''"},
      {"qdot_est1", "1e999", "column qdot_est1: not a number: '1e999'"},
      {"ec_true", "0x10", "column ec_true: not a number: '0x10'"},
      {"q1", "+-5", "column q1: not a number: '+-5'"},  // one sign at most
      {"tick", "+-5", "column tick: not a number: '+-5'"},
      {"fault", "+-1", "column fault: not a number: '+-1'"},
      {"wake_latency_us", "2e9",
       "column wake_latency_us: not a time in [-1e9, 1e9] us: 2000000000.000000"},
      {"exec_us", "nan", "column exec_us: not a time in [-1e9, 1e9] us: nan"},
      {"exec_us", "-inf", "column exec_us: not a time in [-1e9, 1e9] us: -inf"},
      {"exec_us", "1e39", "column exec_us: not a number: '1e39'"},
  };
  for (const Case& c : cases) {
    CsvCells csv(csv_of(2));
    csv.set(2, c.column, c.cell);
    EXPECT_EQ(error_of(csv.text()), std::string("run.csv:3: ") + c.error);
  }
  // Every column names itself.
  const CsvCells header(csv_of(0));
  for (const std::string& column : header.lines[0]) {
    CsvCells csv(csv_of(2));
    csv.set(2, column, "x");
    EXPECT_EQ(error_of(csv.text()),
              "run.csv:3: column " + column +
                  (column == "state" ? ": unknown state 'x'" : ": not a number: 'x'"));
  }
}

// Of a row's bad cells the first in the columns' order is named. (Before the column table the
// reader had an order of its own: omega_d1 before ec, a bad exec_us before a wake_latency_us
// out of range.)
TEST(TelemetryRead, OfSeveralBadCellsTheFirstIsNamed) {
  CsvCells csv(csv_of(2));
  csv.set(2, "omega_d1", "y");
  csv.set(2, "ec", "x");
  EXPECT_EQ(error_of(csv.text()), "run.csv:3: column ec: not a number: 'x'");
  csv = CsvCells(csv_of(2));
  csv.set(2, "wake_latency_us", "2e9");
  csv.set(2, "exec_us", "x");
  EXPECT_EQ(error_of(csv.text()),
            "run.csv:3: column wake_latency_us: not a time in [-1e9, 1e9] us: 2000000000.000000");
}

}  // namespace telemetry_read_test
}  // namespace armctl
