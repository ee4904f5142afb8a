// The telemetry column table (runtime/telemetry_columns.h) against what it replaced and what
// documents it: the writer's bytes are those of the hand-written format it replaced (kept here
// as the oracle), every column reads back into the field it was written from, and the README's
// "Telemetry columns" lists the table's columns with their units, in order.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "analysis/telemetry_read.h"
#include "runtime/telemetry_columns.h"
#include "runtime/telemetry_csv.h"
#include "support/alloc_counter.h"

namespace armctl {
namespace telemetry_columns_test {

// ---- the oracle: the writer as it was before the table, copied unchanged --------------------

constexpr const char* kLegacyColumns =
    "tick,t,state,fault,warning,config_version,config_applied,q1,q2,y1,y2,yd1,yd2,u1,u2,ec,"
    "ec_true,etrack,det_j,"
    "omega_d1,omega_d2,theta1,theta2,xi1,xi2,qd1,qd2,qdot_est1,qdot_est2";
constexpr const char* kLegacyTimingColumns = ",wake_latency_us,exec_us";

std::size_t legacy_format_csv_row(char* buf, const TickRecord& r, bool with_timing) {
  // Leave room for the timing columns and the newline whatever the first part took.
  constexpr std::size_t kMainCap = kCsvRowMaxBytes - 64;
  int n = std::snprintf(buf, kMainCap,
                        "%llu,%.6f,%s,%d,%d,%u,%d,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.6g,%.6g,%.9g,"
                        "%.9g,%.9g,%.6g,%.6g,%.6g,%.6g,%.6g,%.9g,%.9g,%.9g,%.9g,%.6g,%.6g",
                        static_cast<unsigned long long>(r.tick), r.t_s, to_string(r.state),
                        static_cast<int>(r.fault), static_cast<int>(r.warning), r.config_version,
                        r.config_applied ? 1 : 0, r.q[0], r.q[1], r.y[0], r.y[1], r.yd[0], r.yd[1],
                        r.u[0], r.u[1], r.ec_m, r.ec_true_m, r.etrack_m, r.det_j, r.omega_d[0],
                        r.omega_d[1], r.theta[0], r.theta[1], r.xi[0], r.xi[1], r.qd[0], r.qd[1],
                        r.qdot_est[0], r.qdot_est[1]);
  std::size_t len = std::min<std::size_t>(n < 0 ? 0 : static_cast<std::size_t>(n), kMainCap - 1);
  if (with_timing) {
    n = std::snprintf(buf + len, kCsvRowMaxBytes - len - 1, ",%.3f,%.3f", r.wake_latency_us,
                      r.exec_us);
    len +=
        std::min<std::size_t>(n < 0 ? 0 : static_cast<std::size_t>(n), kCsvRowMaxBytes - len - 2);
  }
  buf[len++] = '\n';
  return len;
}

// ---- records with unusual values -------------------------------------------------------------

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kDoubleMax = std::numeric_limits<double>::max();
constexpr double kDenormal = std::numeric_limits<double>::denorm_min();
constexpr float kFloatMax = std::numeric_limits<float>::max();

// Every double of the record (the pairs' elements included), in the writer's order.
std::vector<double*> doubles_of(TickRecord& r) {
  return {&r.t_s,   &r.q[0],       &r.q[1],       &r.y[0],        &r.y[1],       &r.yd[0],
          &r.yd[1], &r.u[0],       &r.u[1],       &r.ec_m,        &r.ec_true_m,  &r.etrack_m,
          &r.det_j, &r.omega_d[0], &r.omega_d[1], &r.theta[0],    &r.theta[1],   &r.xi[0],
          &r.xi[1], &r.qd[0],      &r.qd[1],      &r.qdot_est[0], &r.qdot_est[1]};
}

TickRecord all_doubles(double v) {
  TickRecord r;
  for (double* d : doubles_of(r)) *d = v;
  return r;
}

// What the loop writes, and then every kind of value a double or a float can hold, in every
// field; the integers at their extremes; every state and fault, and codes the enums lack.
std::vector<TickRecord> unusual_records() {
  std::vector<TickRecord> out;
  out.push_back(TickRecord{});  // ec_true is NaN by default
  TickRecord running;
  running.tick = 123456;
  running.t_s = 12.345678912;
  running.state = LoopState::kRunning;
  running.config_version = 3;
  running.q = {0.7853981633974483, -1.5707963267948966};
  running.y = {0.43301270189221935, 0.25};
  running.yd = {0.4330127, 0.2500001};
  running.u = {-2.718281828, 9.87654321};
  running.ec_m = 1.234567890123e-7;
  running.ec_true_m = -9.87654321e-8;
  running.det_j = 0.01234567;
  running.omega_d = {0.1, -0.2};
  running.theta = {1e-12, -3.3};
  running.xi = {4.4e-5, -5.5e5};
  running.qd = {6.0, -7.0};
  running.qdot_est = {123456789.0, -0.000123456789};
  running.wake_latency_us = 12.3456f;
  running.exec_us = 3.0005f;
  out.push_back(running);
  for (const double v : {-0.0, -1.0, 1e300, -1e300, kDoubleMax, -kDoubleMax, kDenormal, -kDenormal,
                         std::numeric_limits<double>::min(), 1e-300, kNan, -kNan, kInf, -kInf,
                         0.5e-6, 999999.9999995, 123456789012.3456789}) {
    out.push_back(all_doubles(v));
  }
  // Each field alone unusual, the others ordinary: a value in the wrong column would show.
  for (std::size_t i = 0; i < doubles_of(running).size(); ++i) {
    for (const double v : {kNan, -kInf, -kDoubleMax, kDenormal}) {
      TickRecord r = running;
      *doubles_of(r)[i] = v;
      out.push_back(r);
    }
  }
  for (const float v : {-0.0f, kFloatMax, -kFloatMax, std::numeric_limits<float>::denorm_min(),
                        std::numeric_limits<float>::quiet_NaN(),
                        -std::numeric_limits<float>::infinity(), -1e9f, 0.0005f, 0.0015f}) {
    TickRecord r = running;
    r.wake_latency_us = v;
    out.push_back(r);
    r = running;
    r.exec_us = v;
    out.push_back(r);
  }
  TickRecord extremes = all_doubles(-kDoubleMax);  // the longest row there is
  extremes.tick = std::numeric_limits<std::uint64_t>::max();
  extremes.config_version = std::numeric_limits<std::uint32_t>::max();
  extremes.config_applied = true;
  extremes.state = LoopState::kStopping;
  extremes.fault = FaultCode::kFatalSignal;
  extremes.wake_latency_us = -kFloatMax;
  extremes.exec_us = -kFloatMax;
  out.push_back(extremes);
  for (int s = 0; s <= 4; ++s) {  // 4 is no LoopState: written "unknown"
    TickRecord r = running;
    r.state = static_cast<LoopState>(s);
    out.push_back(r);
  }
  for (const int f : {0, 1, 5, 10, 11, 12, 13, 14, 200, 255}) {
    TickRecord r = running;
    r.fault = static_cast<FaultCode>(f);
    r.config_applied = f % 2 == 1;
    out.push_back(r);
  }
  return out;
}

// Records of random bits: every double and float any bit pattern makes (NaNs with payloads,
// denormals, infinities), integers of any size.
std::vector<TickRecord> random_records(std::size_t n) {
  std::mt19937_64 rng(20240612);
  std::vector<TickRecord> out;
  for (std::size_t k = 0; k < n; ++k) {
    TickRecord r;
    for (double* d : doubles_of(r)) {
      const std::uint64_t bits = rng();
      std::memcpy(d, &bits, sizeof *d);
    }
    const auto bits32 = static_cast<std::uint32_t>(rng());
    std::memcpy(&r.wake_latency_us, &bits32, sizeof r.wake_latency_us);
    const auto more_bits32 = static_cast<std::uint32_t>(rng() >> 32);
    std::memcpy(&r.exec_us, &more_bits32, sizeof r.exec_us);
    r.tick = rng();
    r.config_version = static_cast<std::uint32_t>(rng());
    r.config_applied = (rng() & 1) != 0;
    r.state = static_cast<LoopState>(rng() % 7);
    r.warning = static_cast<FaultCode>(rng() % 8);
    r.fault = static_cast<FaultCode>(rng() % 14);
    out.push_back(r);
  }
  return out;
}

std::string header_of(bool with_timing) {
  char* text = nullptr;
  std::size_t size = 0;
  std::FILE* mem = open_memstream(&text, &size);
  write_csv_header(mem, with_timing);
  std::fclose(mem);
  std::string out(text, size);
  std::free(text);
  return out;
}

// ---- the writer: the same bytes as before ----------------------------------------------------

TEST(TelemetryColumns, TheHeaderIsTheOneWrittenBefore) {
  const std::string without = std::string(kLegacyColumns) + "\n";
  const std::string with = std::string(kLegacyColumns) + kLegacyTimingColumns + "\n";
  EXPECT_EQ(header_of(false), without);
  EXPECT_EQ(header_of(true), with);
  EXPECT_EQ(csv_header_bytes(false), without.size());
  EXPECT_EQ(csv_header_bytes(true), with.size());
}

TEST(TelemetryColumns, RowsAreByteForByteThoseOfTheFormatBefore) {
  std::vector<TickRecord> records = unusual_records();
  const std::vector<TickRecord> random = random_records(20000);
  records.insert(records.end(), random.begin(), random.end());
  std::size_t longest = 0;
  for (const TickRecord& r : records) {
    for (const bool with_timing : {false, true}) {
      // A guard after the row's capacity: nothing may be written past kCsvRowMaxBytes.
      char got[kCsvRowMaxBytes + 16];
      std::memset(got, '#', sizeof got);
      char want[kCsvRowMaxBytes];
      const std::size_t got_len = format_csv_row(got, r, with_timing);
      const std::size_t want_len = legacy_format_csv_row(want, r, with_timing);
      ASSERT_EQ(std::string(got, got_len), std::string(want, want_len))
          << "tick " << r.tick << ", with_timing " << with_timing;
      ASSERT_EQ(std::string(got + kCsvRowMaxBytes, 16), std::string(16, '#'));
      longest = std::max(longest, got_len);
    }
  }
  // The longest row (-DBL_MAX at %.6f is 317 characters) is far from being cut.
  EXPECT_LT(longest, kCsvRowMaxBytes - 64);
  RecordProperty("longest_row_bytes", std::to_string(longest));
}

TEST(TelemetryColumns, FormattingARowAllocatesNothing) {
  ARMCTL_SKIP_IF_ALLOCATIONS_UNCOUNTED();
  const std::vector<TickRecord> records = unusual_records();
  char row[kCsvRowMaxBytes];
  (void)format_csv_row(row, records[1], true);  // warm-up: stdio's first use may set itself up
  const std::size_t before = test::allocations_on_this_thread();
  for (const TickRecord& r : records) (void)format_csv_row(row, r, true);  // -DBL_MAX at %f too
  EXPECT_EQ(test::allocations_on_this_thread() - before, 0u);
}

// ---- the reader: every column comes back into its field --------------------------------------

// Records that the reader accepts (a known state and fault, increasing ticks, timing within
// 1e9 us): written, read back and written again, every row is the same.
TEST(TelemetryColumns, EveryColumnReadsBackIntoTheFieldItWasWrittenFrom) {
  std::vector<TickRecord> records = unusual_records();
  const std::vector<TickRecord> random = random_records(5000);
  records.insert(records.end(), random.begin(), random.end());
  std::uint64_t tick = 0;
  std::vector<TickRecord> readable;
  for (TickRecord r : records) {
    if (std::string_view(to_string(r.state)) == "unknown" ||
        std::string_view(to_string(r.fault)) == "unknown") {
      continue;
    }
    for (float* v : {&r.wake_latency_us, &r.exec_us}) {
      if (!(std::abs(*v) <= 1e9f)) *v = 1.5f;
    }
    r.tick = tick++;
    readable.push_back(r);
  }
  for (const bool with_timing : {false, true}) {
    std::string csv = header_of(with_timing);
    std::vector<std::string> rows;
    char buf[kCsvRowMaxBytes];
    for (const TickRecord& r : readable) {
      rows.emplace_back(buf, format_csv_row(buf, r, with_timing));
      csv += rows.back();
    }
    std::istringstream in(csv);
    const Telemetry t = parse_telemetry_csv(in, "run.csv");
    EXPECT_EQ(t.has_timing, with_timing);
    EXPECT_TRUE(t.warnings.empty());
    ASSERT_EQ(t.rows.size(), readable.size());
    for (std::size_t i = 0; i < readable.size(); ++i) {
      ASSERT_EQ(std::string(buf, format_csv_row(buf, t.rows[i], with_timing)), rows[i])
          << "row " << i;
    }
  }
}

// ---- the README ------------------------------------------------------------------------------

// "name [unit]" of every column the README's "Telemetry columns" table lists: a row may name
// several (`q1`, `q2`), all of the row's unit.
std::vector<std::string> readme_columns() {
  std::ifstream in(std::string(ARMCTL_SOURCE_DIR) + "/README.md");
  EXPECT_TRUE(in) << "cannot read README.md";
  std::vector<std::string> out;
  std::string line;
  bool in_section = false;
  while (std::getline(in, line)) {
    if (line.rfind("## ", 0) == 0) {
      in_section = line == "## Telemetry columns";
      continue;
    }
    if (!in_section || line.rfind("| `", 0) != 0) continue;  // not a row naming columns
    const std::size_t first_bar = line.find('|', 1);
    const std::size_t second_bar = line.find('|', first_bar + 1);
    if (first_bar == std::string::npos || second_bar == std::string::npos) {
      ADD_FAILURE() << "README: a telemetry column row without a unit cell: " << line;
      continue;
    }
    std::string unit = line.substr(first_bar + 1, second_bar - first_bar - 1);
    unit.erase(0, unit.find_first_not_of(' '));
    unit.erase(unit.find_last_not_of(' ') + 1);
    const std::string names = line.substr(1, first_bar - 1);
    for (std::size_t open = names.find('`'); open != std::string::npos;
         open = names.find('`', open)) {
      const std::size_t close = names.find('`', open + 1);
      if (close == std::string::npos) break;
      out.push_back(names.substr(open + 1, close - open - 1) + " [" + unit + "]");
      open = close + 1;
    }
  }
  return out;
}

TEST(TelemetryColumns, TheReadmeListsEveryColumnWithItsUnitInOrder) {
  std::vector<std::string> table;
  for (const TelemetryColumn& c : kTelemetryColumns) {
    table.push_back(std::string(c.name) + " [" + std::string(c.unit) + "]");
  }
  EXPECT_EQ(readme_columns(), table)
      << "README.md, \"Telemetry columns\", and runtime/telemetry_columns.h disagree";
}

}  // namespace telemetry_columns_test
}  // namespace armctl
