#include "config/trajectory_file.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "base/numbers.h"
#include "base/text.h"

namespace armctl {

namespace {

constexpr std::array<const char*, 7> kTrajColumnNames = {"t", "x", "y", "xd", "yd", "xdd", "ydd"};
constexpr std::string_view kTrajHeader3 = "t,x,y";
constexpr std::string_view kTrajHeader7 = "t,x,y,xd,yd,xdd,ydd";

// The comma-separated fields of line, trimmed; their count.
std::size_t traj_split(std::string_view line, std::vector<std::string_view>& out) {
  split(line, ',', out);
  for (std::string_view& field : out) field = trim(field);
  return out.size();
}

// Seconds with 4 decimals, or more for a small value: at least 3 significant digits. The
// decimal exponent is that of v rounded to 3 digits (0.000999999 prints as 0.00100).
std::string traj_format_s(double v) {
  int decimals = 4;
  if (v != 0.0 && std::isfinite(v)) {
    std::array<char, 32> scientific{};
    std::snprintf(scientific.data(), scientific.size(), "%.2e", std::fabs(v));
    const int exponent = std::atoi(std::strchr(scientific.data(), 'e') + 1);
    decimals = std::clamp(2 - exponent, 4, 12);
  }
  std::array<char, 64> buf{};
  std::snprintf(buf.data(), buf.size(), "%.*f", decimals, v);
  return buf.data();
}

std::string traj_row(int line, const std::string& what) {
  return "row " + std::to_string(line) + ": " + what;
}

// Reads the file line by line; the first error stops it.
class TrajCsvReader {
 public:
  bool line(std::string_view raw, int line_no);
  bool finish();
  std::string error;
  std::vector<TrajectorySample> samples;
  std::vector<int> lines;

 private:
  bool header(std::string_view text, int line_no);
  bool column_count(std::size_t n, int line_no);
  bool numbers(const std::vector<std::string_view>& fields, int line_no, std::array<double, 7>& v);
  bool time_increases(double t_s, int line_no);
  bool fail(int line_no, const std::string& what) {
    error = traj_row(line_no, what);
    return false;
  }

  std::size_t columns_ = 0;  // 3 or 7 once known
  int columns_line_ = 0;     // the row that fixed them (0: the header)
  bool content_seen_ = false;
};

bool TrajCsvReader::line(std::string_view raw, int line_no) {
  const std::string_view text = trim(raw);
  if (text.empty() || text.front() == '#') return true;
  const bool first = !content_seen_;
  content_seen_ = true;
  std::vector<std::string_view> fields;
  const std::size_t n = traj_split(text, fields);
  double t_first = 0.0;
  const bool has_letter = std::any_of(fields[0].begin(), fields[0].end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z');
  });
  if (first && has_letter && read_number(fields[0], t_first) == NumberText::kNotNumber) {
    return header(text, line_no);
  }
  if (!column_count(n, line_no)) return false;
  std::array<double, 7> v{};
  if (!numbers(fields, line_no, v) || !time_increases(v[0], line_no)) return false;
  if (samples.size() == kMaxTrajectoryFileRows) {
    return fail(line_no, "more than " + std::to_string(kMaxTrajectoryFileRows) + " samples");
  }
  TrajectorySample s;
  s.t_s = v[0];
  s.y = Vec2(v[1], v[2]);
  if (columns_ == 7) {
    s.ydot = Vec2(v[3], v[4]);
    s.yddot = Vec2(v[5], v[6]);
  }
  samples.push_back(s);
  lines.push_back(line_no);
  return true;
}

bool TrajCsvReader::header(std::string_view text, int line_no) {
  std::vector<std::string_view> fields;
  const std::size_t n = traj_split(text, fields);
  std::string names;
  for (std::size_t i = 0; i < n; ++i) names += (i > 0 ? "," : "") + std::string(fields[i]);
  if (names != kTrajHeader3 && names != kTrajHeader7) {
    return fail(line_no, "the header must be " + std::string(kTrajHeader3) + " or " +
                             std::string(kTrajHeader7) + ", not '" + std::string(text) + "'");
  }
  columns_ = n;
  columns_line_ = 0;
  return true;
}

bool TrajCsvReader::column_count(std::size_t n, int line_no) {
  if (columns_ == 0) {
    if (n != 3 && n != 7) {
      return fail(line_no, "expected 3 or 7 numbers, got " + std::to_string(n));
    }
    columns_ = n;
    columns_line_ = line_no;
    return true;
  }
  if (n == columns_) return true;
  const std::string_view names = columns_ == 3 ? kTrajHeader3 : kTrajHeader7;
  const std::string why =
      columns_line_ == 0 ? "as the header names" : "as in row " + std::to_string(columns_line_);
  return fail(line_no, "expected " + std::to_string(columns_) + " numbers (" + std::string(names) +
                           ", " + why + "), got " + std::to_string(n));
}

bool TrajCsvReader::numbers(const std::vector<std::string_view>& fields, int line_no,
                            std::array<double, 7>& v) {
  for (std::size_t i = 0; i < columns_; ++i) {
    const std::string quoted = "'" + std::string(fields[i]) + "'";
    switch (read_number(fields[i], v[i])) {
      case NumberText::kOk:
        break;
      case NumberText::kNotNumber:
        return fail(line_no, std::string(kTrajColumnNames[i]) + " is not a number: " + quoted);
      case NumberText::kNotFinite:
        return fail(line_no, std::string(kTrajColumnNames[i]) + " is not finite: " + quoted);
      case NumberText::kOutOfRange:
        return fail(line_no, std::string(kTrajColumnNames[i]) + " is out of range: " + quoted);
    }
  }
  return true;
}

bool TrajCsvReader::time_increases(double t_s, int line_no) {
  if (samples.empty() || t_s > samples.back().t_s) return true;
  const double before_s = samples.back().t_s;
  std::string now = traj_format_s(t_s), before = traj_format_s(before_s);
  if (now == before && t_s != before_s) {  // distinct times that print alike: all the digits
    std::array<char, 64> a{}, b{};
    std::snprintf(a.data(), a.size(), "%.17g", t_s);
    std::snprintf(b.data(), b.size(), "%.17g", before_s);
    now = a.data();
    before = b.data();
  }
  return fail(line_no, "time " + now + " s is not after the previous row's " + before +
                           " s (times must increase)");
}

// The counts and the even steps, which need the whole file.
bool TrajCsvReader::finish() {
  if (samples.size() < kMinTrajectoryFileRows) {
    error = std::to_string(samples.size()) + " samples: a trajectory file needs at least " +
            std::to_string(kMinTrajectoryFileRows);
    return false;
  }
  std::vector<double> steps_s(samples.size() - 1);
  for (std::size_t i = 1; i < samples.size(); ++i) {
    steps_s[i - 1] = samples[i].t_s - samples[i - 1].t_s;
  }
  std::vector<double> sorted = steps_s;
  const auto middle = sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2);
  std::nth_element(sorted.begin(), middle, sorted.end());
  const double median_s = *middle;
  for (std::size_t i = 0; i < steps_s.size(); ++i) {
    if (std::fabs(steps_s[i] - median_s) > kTrajectoryFileStepTolerance * median_s) {
      return fail(lines[i + 1], "time step " + traj_format_s(steps_s[i]) +
                                    " s differs from the file's " + traj_format_s(median_s) +
                                    " s by more than 1 %");
    }
  }
  return true;
}

}  // namespace

bool parse_trajectory_csv(std::string_view text, std::vector<TrajectorySample>& out,
                          std::string& error, std::vector<int>* sample_lines) {
  TrajCsvReader reader;
  int line_no = 0;
  bool ok = true;
  while (ok && !text.empty()) {
    const std::size_t newline = text.find('\n');
    ok = reader.line(text.substr(0, newline), ++line_no);
    text.remove_prefix(newline == std::string_view::npos ? text.size() : newline + 1);
  }
  ok = ok && reader.finish();
  out.clear();
  if (sample_lines != nullptr) sample_lines->clear();
  if (!ok) {
    error = reader.error;
    return false;
  }
  out = std::move(reader.samples);
  if (sample_lines != nullptr) *sample_lines = std::move(reader.lines);
  return true;
}

std::optional<std::string> check_file_smoothness(const Trajectory& trajectory, double period_s,
                                                 double max_accel_mps2,
                                                 const std::vector<int>& sample_lines) {
  if (trajectory.kind() != TrajectoryKind::kFile || !(period_s > 0.0)) return std::nullopt;
  const double ticks = std::floor(trajectory.duration_s() / period_s);
  if (!std::isfinite(ticks)) return std::nullopt;
  const auto last = static_cast<std::int64_t>(ticks);
  std::int64_t k = 0;
  const auto accel = [&](std::int64_t tick) {  // |yddot| [m/s^2] at t = k T
    return trajectory.at(static_cast<double>(tick) * period_s).yddot.norm();
  };
  while (k <= last && !(accel(k) > max_accel_mps2)) ++k;
  if (k > last) return std::nullopt;
  double worst = 0.0;
  std::int64_t worst_tick = k;
  for (; k <= last; ++k) {
    const double a = accel(k);
    if (!(a > max_accel_mps2)) break;
    if (a > worst) {
      worst = a;
      worst_tick = k;
    }
  }
  // The sample nearest the worst tick: a spline's |yddot| peaks at a sample, within T/2 of the
  // tick nearest to it, so half a period later the sample at or before is that one.
  const int row = trajectory.file_row_at((static_cast<double>(worst_tick) + 0.5) * period_s);
  const bool mapped = row >= 1 && static_cast<std::size_t>(row) <= sample_lines.size();
  const int line = mapped ? sample_lines[static_cast<std::size_t>(row) - 1] : row;
  std::array<char, 160> what{};
  std::snprintf(what.data(), what.size(),
                "acceleration %.1f m/s^2 exceeds %g m/s^2 (the file's samples are too rough to "
                "track)",
                worst, max_accel_mps2);
  return traj_row(line, what.data());
}

}  // namespace armctl
