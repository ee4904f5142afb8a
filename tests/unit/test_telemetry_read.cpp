// The telemetry reader's handling of files written by a run that did not end well: a last row
// cut short is dropped with a warning (the rows before it are used), and rows out of tick
// order are refused naming the line.
#include <gtest/gtest.h>

#include <sstream>
#include <string>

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

}  // namespace telemetry_read_test
}  // namespace armctl
