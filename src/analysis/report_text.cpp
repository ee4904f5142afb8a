// The report's text: the daemon's summary read back, report.json's runs and report.md.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "analysis/report.h"
#include "base/error.h"
#include "base/json.h"
#include "config/output_file.h"
#include "runtime/timing_json.h"

namespace armctl {

namespace fs = std::filesystem;

DaemonSummary read_summary(const std::string& path) {
  DaemonSummary s;
  s.path = path;
  std::ifstream in(path, std::ios::binary);
  if (!in) throw AnalysisError(path + ": cannot read the daemon summary: " + std::strerror(errno));
  nlohmann::json n;
  try {
    n = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw AnalysisError(path + ": cannot read the daemon summary: " + e.what());
  }
  if (!n.is_object())
    throw AnalysisError(path + ": not a JSON object (expected armctld --summary)");
  const auto count = [&](const char* key, std::optional<unsigned long long>& out) {
    if (const auto it = n.find(key); it != n.end() && it->is_number_unsigned())
      out = it->get<unsigned long long>();
  };
  count("overruns", s.overruns);
  count("missed_periods", s.missed_periods);
  count("telemetry_dropped", s.telemetry_dropped);
  count("telemetry_rows", s.telemetry_rows);
  count("ticks_run", s.ticks_run);
  const auto timing = [&](const char* key, std::optional<TimingSummary>& out) {
    const auto t = n.find(key);
    if (t == n.end() || !t->is_object()) return;
    TimingSummary v;
    const auto get = [&](const char* k, double& d) {
      if (const auto it = t->find(k); it != t->end() && it->is_number()) d = it->get<double>();
    };
    get("min", v.min_us);
    get("mean", v.mean_us);
    get("p50", v.p50_us);
    get("p99", v.p99_us);
    get("p999", v.p999_us);
    get("max", v.max_us);
    if (const auto it = t->find("samples"); it != t->end() && it->is_number_unsigned())
      v.samples = it->get<unsigned long long>();
    out = v;
  };
  timing("wake_latency_us", s.latency_us);
  timing("exec_us", s.exec_us);
  const auto real = [&](const char* key, std::optional<double>& out) {
    if (const auto it = n.find(key); it != n.end() && it->is_number()) out = it->get<double>();
  };
  real("contour_pp_m", s.contour_pp_m);
  real("contour_rms_m", s.contour_rms_m);
  return s;
}

namespace {

std::string mm(double m_value) {
  return std::isfinite(m_value) ? strf("%.4f", m_value * 1e3) : std::string("n/a");
}

}  // namespace

Json run_json(const Run& r, const ReportOptions& o) {
  const RunMetrics& m = r.m;
  Json j{{"file", r.path},
         {"label", r.label},
         {"controller", m.controller},
         {"source", m.has_timing ? "armctld" : "armctl simulate"},
         {"rows", m.rows},
         {"first_tick", m.first_tick},
         {"last_tick", m.last_tick},
         {"tick_step", m.tick_step},
         {"period_s", m.period_s},
         {"period_inferred", m.period_inferred},
         {"running_rows", m.running_rows},
         {"running_s", m.running_s},
         {"final_state", to_string(m.final_state)},
         {"fault", m.fault == FaultCode::kNone ? "none" : to_string(m.fault)}};
  if (m.fault != FaultCode::kNone) {
    j["fault_tick"] = m.fault_tick;
    j["fault_t_s"] = m.fault_t_s;
  }
  j["settle_s"] = o.metrics.settle_s;
  j["contour_samples"] = m.contour_samples;
  j["contour_pp_m"] = m.contour_pp_m;
  j["contour_rms_m"] = m.contour_rms_m;
  j["contour_true_pp_m"] = m.contour_true_pp_m;
  j["track_max_m"] = m.track_max_m;
  j["track_rms_m"] = m.track_rms_m;
  j["max_abs_u_V"] = m.max_abs_u_settled_V;
  j["cartesian_error_m"] = Json{{"max_abs", json_pair(m.err_max_abs_m[0], m.err_max_abs_m[1])},
                                {"rms", json_pair(m.err_rms_m[0], m.err_rms_m[1])},
                                {"pp", json_pair(m.err_pp_m[0], m.err_pp_m[1])}};
  j["max_abs_u_run_V"] = json_pair(m.max_abs_u_V[0], m.max_abs_u_V[1]);
  j["saturation"] = Json{{"u_limit_V", o.metrics.u_limit_V},
                         {"rows", m.saturated_rows},
                         {"time_s", json_pair(m.saturated_s[0], m.saturated_s[1])},
                         {"rows_any", m.saturated_rows_any},
                         {"time_any_s", m.saturated_any_s}};
  if (m.has_timing) {
    Json t{{"wake_latency_us", timing_json(m.latency_us)},
           {"exec_us", timing_json(m.exec_us)},
           {"max_busy_us", m.max_busy_us},
           {"overrun_rows", m.overrun_rows}};
    if (m.tick_step == 1) {
      t["missing_ticks"] = m.missing_ticks;
      t["gaps"] = m.gaps;
      t["missing_after_overrun"] = m.missing_after_overrun;
      t["missing_other"] = m.missing_other;
    }
    j["timing_from_csv"] = std::move(t);
  }
  if (r.summary) {
    const DaemonSummary& s = *r.summary;
    Json t{{"file", s.path}};
    const auto opt = [&t](const char* k, const auto& v) {
      if (v) t[k] = *v;
    };
    opt("ticks_run", s.ticks_run);
    opt("overruns", s.overruns);
    opt("missed_periods", s.missed_periods);
    opt("telemetry_dropped", s.telemetry_dropped);
    opt("telemetry_rows", s.telemetry_rows);
    if (s.latency_us) t["wake_latency_us"] = timing_json(*s.latency_us);
    if (s.exec_us) t["exec_us"] = timing_json(*s.exec_us);
    opt("contour_pp_m", s.contour_pp_m);
    opt("contour_rms_m", s.contour_rms_m);
    j["daemon_summary"] = std::move(t);
  }
  j["figures"] = r.figures;
  return j;
}

namespace {

// The report's table: a column per run, a row per figure.
class RunTable {
 public:
  RunTable(std::ostringstream& md, const std::vector<Run>& runs) : md_(md), runs_(runs) {}

  void head() {
    md_ << "| | ";
    for (const Run& r : runs_) md_ << r.label << " | ";
    md_ << "\n|---|";
    for (std::size_t i = 0; i < runs_.size(); ++i) md_ << "---:|";
    md_ << "\n";
  }
  // "| name | cell(run 1) | cell(run 2) | ...".
  template <typename Cell>
  void row(const std::string& name, Cell cell) {
    md_ << "| " << name << " | ";
    for (const Run& r : runs_) md_ << cell(r) << " | ";
    md_ << "\n";
  }

 private:
  std::ostringstream& md_;
  const std::vector<Run>& runs_;
};

// What each run is: its file, controller, source, rows, period and how it ended.
void run_rows(RunTable& t) {
  t.row("file", [](const Run& r) { return "`" + r.path + "`"; });
  t.row("controller (inferred)", [](const Run& r) { return r.m.controller; });
  t.row("source",
        [](const Run& r) { return std::string(r.m.has_timing ? "armctld" : "simulate"); });
  t.row("rows / tick step", [](const Run& r) {
    return strf("%zu / %llu", r.m.rows, static_cast<unsigned long long>(r.m.tick_step));
  });
  t.row("period T [ms]", [](const Run& r) {
    return strf("%g%s", r.m.period_s * 1e3, r.m.period_inferred ? "" : " (assumed)");
  });
  t.row("Running [s]", [](const Run& r) { return strf("%.3f", r.m.running_s); });
  t.row("final state / fault", [](const Run& r) {
    return std::string(to_string(r.m.final_state)) +
           (r.m.fault == FaultCode::kNone
                ? ""
                : strf(" / %s at t = %.3f s", to_string(r.m.fault), r.m.fault_t_s));
  });
}

// The contouring error (Section 4.5) and the Cartesian errors after the settle time [mm].
void error_rows(RunTable& t) {
  t.row("**contour p-p [mm]**", [](const Run& r) { return "**" + mm(r.m.contour_pp_m) + "**"; });
  t.row("contour RMS [mm]", [](const Run& r) { return mm(r.m.contour_rms_m); });
  t.row("contour p-p of the true position [mm] (sim)",
        [](const Run& r) { return mm(r.m.contour_true_pp_m); });
  t.row("tracking max |y_d - y| [mm]", [](const Run& r) { return mm(r.m.track_max_m); });
  t.row("tracking RMS |y_d - y| [mm]", [](const Run& r) { return mm(r.m.track_rms_m); });
  t.row("samples after settle", [](const Run& r) {
    return std::to_string(static_cast<unsigned long long>(r.m.contour_samples));
  });
  for (int j = 0; j < 2; ++j) {
    t.row(strf("max abs(y_d%d - y%d) [mm]", j + 1, j + 1),
          [j](const Run& r) { return mm(r.m.err_max_abs_m[j]); });
    t.row(strf("RMS (y_d%d - y%d) [mm]", j + 1, j + 1),
          [j](const Run& r) { return mm(r.m.err_rms_m[j]); });
  }
}

// The voltages [V] and the time at the limit u_limit_V [s].
void voltage_rows(RunTable& t, double u_limit_V) {
  t.row("max abs(u) after settle [V]",
        [](const Run& r) { return strf("%.4f", r.m.max_abs_u_settled_V); });
  t.row("max abs(u1), abs(u2), whole run [V]",
        [](const Run& r) { return strf("%.4f, %.4f", r.m.max_abs_u_V[0], r.m.max_abs_u_V[1]); });
  t.row(strf("time in saturation u1, u2 [s] (>= %g V)", u_limit_V),
        [](const Run& r) { return strf("%.3f, %.3f", r.m.saturated_s[0], r.m.saturated_s[1]); });
}

// Timing from the CSV's columns (daemon runs; "-" for the others) [us].
void csv_timing_rows(RunTable& t) {
  const auto timing = [](const TimingSummary& s) {
    return strf("%.0f / %.0f / %.0f / %.0f / %.1f", s.p50_us, s.p99_us, s.p999_us, s.max_us,
                s.mean_us);
  };
  t.row("wake latency p50/p99/p99.9/max/mean [us] (CSV)",
        [&](const Run& r) { return r.m.has_timing ? timing(r.m.latency_us) : std::string("-"); });
  t.row("execution p50/p99/p99.9/max/mean [us] (CSV)",
        [&](const Run& r) { return r.m.has_timing ? timing(r.m.exec_us) : std::string("-"); });
  t.row("overruns: rows with latency + exec >= T (CSV)", [](const Run& r) {
    return r.m.has_timing ? std::to_string(static_cast<unsigned long long>(r.m.overrun_rows))
                          : std::string("-");
  });
  t.row("ticks missing from the CSV (after an overrun / other)", [](const Run& r) {
    if (!r.m.has_timing) return std::string("-");
    if (r.m.tick_step != 1) return std::string("n/a (decimated)");
    return strf("%llu (%llu / %llu)", static_cast<unsigned long long>(r.m.missing_ticks),
                static_cast<unsigned long long>(r.m.missing_after_overrun),
                static_cast<unsigned long long>(r.m.missing_other));
  });
}

// The daemon's own counters, from its --summary JSON where one was given.
void summary_rows(RunTable& t) {
  const auto from_summary = [](const Run&, const std::optional<unsigned long long>& v) {
    return v ? std::to_string(*v) : std::string("-");
  };
  t.row("overruns (daemon summary)", [&](const Run& r) {
    return r.summary ? from_summary(r, r.summary->overruns) : std::string("-");
  });
  t.row("missed periods (daemon summary)", [&](const Run& r) {
    return r.summary ? from_summary(r, r.summary->missed_periods) : std::string("-");
  });
  t.row("telemetry dropped (daemon summary)", [&](const Run& r) {
    return r.summary ? from_summary(r, r.summary->telemetry_dropped) : std::string("-");
  });
  t.row("wake latency p50/p99/p99.9/max [us] (daemon, every tick)", [&](const Run& r) {
    if (!r.summary || !r.summary->latency_us) return std::string("-");
    const TimingSummary& s = *r.summary->latency_us;
    return strf("%.0f / %.0f / %.0f / %.0f", s.p50_us, s.p99_us, s.p999_us, s.max_us);
  });
}

void figures_section(std::ostringstream& md, const std::vector<Run>& runs,
                     const std::vector<std::string>& overlays) {
  md << "\n## Figures\n\n";
  for (const std::string& f : overlays) md << "![" << f << "](" << f << ")\n\n";
  for (const Run& r : runs) {
    md << "### " << r.label << "\n\n";
    for (const std::string& f : r.figures) md << "![" << f << "](" << f << ")\n\n";
  }
}

}  // namespace

std::string markdown(const std::vector<Run>& runs, const std::vector<std::string>& overlays,
                     const ReportOptions& o) {
  std::ostringstream md;
  md << "# armctl report\n\n";
  md << strf(
      "Telemetry of %zu run(s). Contouring and Cartesian errors count the Running rows "
      "with t >= %g s (the definition of ContourStats, which `armctl simulate --json` and "
      "armctld use); saturation is |u_i| >= %g V - 1e-9 over every row.\n\n",
      runs.size(), o.metrics.settle_s, o.metrics.u_limit_V);
  RunTable table(md, runs);
  table.head();
  run_rows(table);
  error_rows(table);
  voltage_rows(table, o.metrics.u_limit_V);
  const bool any_timing =
      std::any_of(runs.begin(), runs.end(), [](const Run& r) { return r.m.has_timing; });
  if (any_timing) {
    csv_timing_rows(table);
    const bool any_summary =
        std::any_of(runs.begin(), runs.end(), [](const Run& r) { return r.summary.has_value(); });
    if (any_summary) summary_rows(table);
    md << "\nTiming from the CSV covers only the rows in the file. An overrun in the daemon is "
          "exactly a row with latency + exec >= T; the periods it skips show as a tick-number "
          "gap right after that row, and a telemetry drop (ring full) as any other gap. With "
          "decimation the CSV cannot tell either. The daemon's own counters are in its "
          "`--summary` JSON (pass it with `--summary`).\n";
  }
  figures_section(md, runs, overlays);
  return md.str();
}

void write_text(const fs::path& file, const std::string& text) {
  if (const auto e = write_file(file.string(), text)) {
    throw Error(*e);
  }
}

bool parse_size(const std::string& text, int& width, int& height) {
  const auto x = text.find('x');
  if (x == std::string::npos) return false;
  try {
    std::size_t a = 0, b = 0;
    const int w = std::stoi(text.substr(0, x), &a);
    const int h = std::stoi(text.substr(x + 1), &b);
    if (a != x || b != text.size() - x - 1) return false;
    if (w < 100 || h < 100 || w > 10000 || h > 10000) return false;
    width = w;
    height = h;
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

std::string file_safe_label(const std::string& text) {
  std::string out;
  for (const char c : text) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '_' || c == '-';
    out += ok ? c : '-';
  }
  return out.empty() ? std::string("run") : out;
}

}  // namespace armctl
