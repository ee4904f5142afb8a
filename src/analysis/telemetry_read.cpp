#include "analysis/telemetry_read.h"

#include <charconv>
#include <cmath>
#include <cstring>
#include <ext/stdio_filebuf.h>
#include <fstream>
#include <stdexcept>
#include <string_view>
#include <utility>

#include "config/input_file.h"

namespace armctl {

namespace {

constexpr float kMaxTiming_us = 1e9f;  // |wake_latency_us|, |exec_us| accepted [us]

// Splits a CSV line without quoting (the telemetry format never quotes).
void split(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    if (comma == std::string_view::npos) {
      out.push_back(line.substr(start));
      return;
    }
    out.push_back(line.substr(start, comma - start));
    start = comma + 1;
  }
}

template <typename T>
bool parse_number(std::string_view s, T& v) {
  while (!s.empty() && s.front() == ' ') s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\r')) s.remove_suffix(1);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && ptr == s.data() + s.size();
}

}  // namespace

bool parse_loop_state(std::string_view text, LoopState& s) noexcept {
  for (const LoopState c :
       {LoopState::kReady, LoopState::kRunning, LoopState::kStopping, LoopState::kFault}) {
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
  if (!f.ok()) throw std::runtime_error(f.error());
  __gnu_cxx::stdio_filebuf<char> buf(f.release(), std::ios::in);  // closes the descriptor
  std::istream in(&buf);
  return parse_telemetry_csv(in, path);
}

Telemetry parse_telemetry_csv(std::istream& in, const std::string& path) {
  Telemetry t;
  t.path = path;
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(path + ": empty file, expected a header");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  std::vector<std::string_view> cells;
  split(line, cells);
  const auto column = [&](const std::string& name) -> int {
    for (std::size_t i = 0; i < cells.size(); ++i) {
      if (cells[i] == name) return static_cast<int>(i);
    }
    return -1;
  };
  // Required columns, then optional ones (-1 if absent).
  const char* required[] = {"tick", "t", "state", "y1", "y2", "yd1", "yd2", "u1", "u2", "ec"};
  for (const char* name : required) {
    if (column(name) < 0) {
      throw std::runtime_error(path + ": not an armctl telemetry file: no column '" + name +
                               "' in the header");
    }
  }
  const int c_tick = column("tick"), c_t = column("t"), c_state = column("state");
  const int c_fault = column("fault"), c_version = column("config_version");
  const int c_applied = column("config_applied");
  const int c_lat = column("wake_latency_us"), c_exec = column("exec_us");
  t.has_timing = c_lat >= 0 && c_exec >= 0;
  // Pairs of double columns and where they go in the record.
  struct PairCol {
    const char* name;  // the columns are name1 and name2
    Pair TickRecord::*field;
    int a = -1, b = -1;
  };
  PairCol pairs[] = {
      {"q", &TickRecord::q},
      {"y", &TickRecord::y},
      {"yd", &TickRecord::yd},
      {"u", &TickRecord::u},
      {"omega_d", &TickRecord::omega_d},
      {"theta", &TickRecord::theta},
      {"xi", &TickRecord::xi},
      {"qd", &TickRecord::qd},
      {"qdot_est", &TickRecord::qdot_est},
  };
  for (PairCol& p : pairs) {
    p.a = column(std::string(p.name) + "1");
    p.b = column(std::string(p.name) + "2");
  }
  const int c_ec = column("ec"), c_ec_true = column("ec_true"), c_detj = column("det_j");
  const std::size_t ncols = cells.size();

  unsigned long long previous_tick = 0;
  // One data row into t.rows; throws naming the line.
  const auto parse_row = [&](std::string& row, std::size_t lineno) {
    if (!row.empty() && row.back() == '\r') row.pop_back();
    if (row.empty()) return;
    split(row, cells);
    const auto bad = [&](const std::string& what) {
      std::string msg = path;
      msg += ":" + std::to_string(lineno) + ": ";
      msg += what;
      return std::runtime_error(msg);
    };
    if (cells.size() != ncols) {
      throw bad("expected " + std::to_string(ncols) + " columns, got " +
                std::to_string(cells.size()));
    }
    TickRecord r;
    const auto num = [&](int c, auto& v, const char* name, const char* suffix = "") {
      if (c < 0) return;
      if (!parse_number(cells[static_cast<std::size_t>(c)], v)) {
        throw bad(std::string("column ") + name + suffix + ": not a number: '" +
                  std::string(cells[static_cast<std::size_t>(c)]) + "'");
      }
    };
    unsigned long long tick = 0;
    num(c_tick, tick, "tick");
    // Rows follow the loop's ticks: a tick not after the one before is a file put together
    // wrongly (reversed, duplicated), whose figures would mean nothing.
    if (!t.rows.empty() && tick <= previous_tick) {
      throw bad("tick " + std::to_string(tick) + " is not after the previous row's tick " +
                std::to_string(previous_tick));
    }
    previous_tick = tick;
    r.tick = tick;
    num(c_t, r.t_s, "t");
    if (!parse_loop_state(cells[static_cast<std::size_t>(c_state)], r.state)) {
      throw bad("column state: unknown state '" +
                std::string(cells[static_cast<std::size_t>(c_state)]) + "'");
    }
    int fault = 0;
    num(c_fault, fault, "fault");
    // A code the enum does not name (or 256, which would wrap to "none") is not an armctl row.
    if (fault < 0 || fault > 255 ||
        std::string_view(to_string(static_cast<FaultCode>(fault))) == "unknown") {
      throw bad("column fault: unknown fault code " + std::to_string(fault));
    }
    r.fault = static_cast<FaultCode>(fault);
    unsigned version = 0;
    num(c_version, version, "config_version");
    r.config_version = version;
    int applied = 0;
    num(c_applied, applied, "config_applied");
    r.config_applied = applied != 0;
    for (const PairCol& p : pairs) {
      num(p.a, (r.*p.field)[0], p.name, "1");
      num(p.b, (r.*p.field)[1], p.name, "2");
    }
    num(c_ec, r.ec_m, "ec");
    num(c_ec_true, r.ec_true_m, "ec_true");
    num(c_detj, r.det_j, "det_j");
    if (t.has_timing) {
      num(c_lat, r.wake_latency_us, "wake_latency_us");
      num(c_exec, r.exec_us, "exec_us");
      // The daemon measures both from clock readings, so they are finite; beyond 1000 s they
      // are not a measurement either, and the timing histograms sum them in int64 [ns]: a
      // few rows of 1e15 us would overflow that sum.
      for (const auto& [v, name] :
           {std::pair{r.wake_latency_us, "wake_latency_us"}, std::pair{r.exec_us, "exec_us"}}) {
        if (!(std::abs(v) <= kMaxTiming_us)) {
          throw bad(std::string("column ") + name +
                    ": not a time in [-1e9, 1e9] us: " + std::to_string(v));
        }
      }
    }
    t.rows.push_back(r);
  };
  std::size_t lineno = 1;
  // The column indices are all known now; `cells` may point into the next line.
  while (std::getline(in, line)) {
    ++lineno;
    // getline() reached the end without a '\n': this line may be a row cut short.
    const bool unterminated = in.eof();
    try {
      parse_row(line, lineno);
    } catch (const std::runtime_error& e) {
      if (!unterminated) throw;
      t.warnings.push_back(std::string(e.what()) +
                           " (the last row, cut short: ignored, the rows before it are used)");
    }
  }
  return t;
}

}  // namespace armctl
