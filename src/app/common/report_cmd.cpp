#include "app/common/report_cmd.h"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>

#include "app/common/cli.h"
#include "app/common/json.h"
#include "app/common/run_metrics.h"
#include "app/common/telemetry_read.h"

namespace armctl {

namespace {

namespace fs = std::filesystem;

constexpr std::size_t kMaxRuns = 64;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                                    "#9467bd", "#8c564b", "#e377c2", "#17becf"};
constexpr const char* kAxisColours[] = {"#1f77b4", "#d62728"};

std::string strf(const char* f, ...) __attribute__((format(printf, 1, 2)));
std::string strf(const char* f, ...) {
  char buf[1024];
  va_list ap;
  va_start(ap, f);
  std::vsnprintf(buf, sizeof buf, f, ap);
  va_end(ap);
  return buf;
}

// A gnuplot single-quoted string (a quote is written twice).
std::string gp_quote(const std::string& s) {
  std::string out = "'";
  for (const char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream in(s);
  while (std::getline(in, cur, sep)) out.push_back(cur);
  if (!s.empty() && s.back() == sep) out.emplace_back();
  return out;
}

double number_flag(const Args& args, const std::string& flag, double fallback, const char* what) {
  const auto v = args.get(flag);
  if (!v) return fallback;
  try {
    std::size_t used = 0;
    const double d = std::stod(*v, &used);
    if (used == v->size() && std::isfinite(d) && d > 0.0) return d;
  } catch (const std::exception&) {
  }
  throw UsageError(flag + ": expected " + what + ", got '" + *v + "'");
}

// What armctld --summary FILE says about the same run (its counters see every tick; the CSV
// only the rows that reached the file).
struct DaemonSummary {
  std::string path;
  std::optional<unsigned long long> overruns, missed_periods, telemetry_dropped, telemetry_rows,
      ticks_run;
  std::optional<TimingSummary> latency_us, exec_us;
  std::optional<double> contour_pp_m, contour_rms_m;
};

DaemonSummary read_summary(const std::string& path) {
  DaemonSummary s;
  s.path = path;
  YAML::Node n;
  try {
    n = YAML::LoadFile(path);  // JSON is YAML
  } catch (const YAML::Exception& e) {
    throw UsageError(path + ": cannot read the daemon summary: " + e.what());
  }
  if (!n.IsMap()) throw UsageError(path + ": not a JSON object (expected armctld --summary)");
  const auto count = [&](const char* key, std::optional<unsigned long long>& out) {
    if (n[key] && n[key].IsScalar()) out = n[key].as<unsigned long long>();
  };
  count("overruns", s.overruns);
  count("missed_periods", s.missed_periods);
  count("telemetry_dropped", s.telemetry_dropped);
  count("telemetry_rows", s.telemetry_rows);
  count("ticks_run", s.ticks_run);
  const auto timing = [&](const char* key, std::optional<TimingSummary>& out) {
    const YAML::Node t = n[key];
    if (!t || !t.IsMap()) return;
    TimingSummary v;
    const auto get = [&](const char* k, double& d) {
      if (t[k] && t[k].IsScalar() && t[k].Scalar() != "null") d = t[k].as<double>();
    };
    get("min", v.min_us);
    get("mean", v.mean_us);
    get("p50", v.p50_us);
    get("p99", v.p99_us);
    get("p999", v.p999_us);
    get("max", v.max_us);
    if (t["samples"]) v.samples = t["samples"].as<unsigned long long>();
    out = v;
  };
  timing("wake_latency_us", s.latency_us);
  timing("exec_us", s.exec_us);
  const auto real = [&](const char* key, std::optional<double>& out) {
    if (n[key] && n[key].IsScalar() && n[key].Scalar() != "null") out = n[key].as<double>();
  };
  real("contour_pp_m", s.contour_pp_m);
  real("contour_rms_m", s.contour_rms_m);
  return s;
}

struct Run {
  std::string path, label;
  Telemetry tel;
  RunMetrics m;
  std::optional<DaemonSummary> summary;
  std::vector<std::string> figures;  // file names in DIR
};

struct Overlay {
  std::string name;  // figure contour-NAME.png; "" is the all-runs contour.png
  std::vector<std::size_t> runs;
};

struct ReportOptions {
  fs::path out;
  RunMetricsOptions metrics;
  int width = 960, height = 640;
  bool plots = true;
};

std::string pair_json(const std::array<std::uint64_t, 2>& p) {
  return "[" + std::to_string(p[0]) + "," + std::to_string(p[1]) + "]";
}

std::string run_json(const Run& r, const ReportOptions& o) {
  const RunMetrics& m = r.m;
  JsonObject j;
  j.add("file", r.path)
      .add("label", r.label)
      .add("controller", m.controller)
      .add("source", m.has_timing ? "armctld" : "armctl simulate")
      .add("rows", static_cast<unsigned long long>(m.rows))
      .add("first_tick", static_cast<unsigned long long>(m.first_tick))
      .add("last_tick", static_cast<unsigned long long>(m.last_tick))
      .add("tick_step", static_cast<unsigned long long>(m.tick_step))
      .add("period_s", m.period_s)
      .add("period_inferred", m.period_inferred)
      .add("running_rows", static_cast<unsigned long long>(m.running_rows))
      .add("running_s", m.running_s)
      .add("final_state", to_string(m.final_state))
      .add("fault", m.fault == FaultCode::kNone ? "none" : to_string(m.fault));
  if (m.fault != FaultCode::kNone) {
    j.add("fault_tick", static_cast<unsigned long long>(m.fault_tick))
        .add("fault_t_s", m.fault_t_s);
  }
  j.add("settle_s", o.metrics.settle_s)
      .add("contour_samples", static_cast<unsigned long long>(m.contour_samples))
      .add("contour_pp_m", m.contour_pp_m)
      .add("contour_rms_m", m.contour_rms_m)
      .add("contour_true_pp_m", m.contour_true_pp_m)
      .add("max_abs_u_V", m.max_abs_u_settled_V)
      .raw("cartesian_error_m", JsonObject()
                                    .add_pair("max_abs", m.err_max_abs_m[0], m.err_max_abs_m[1])
                                    .add_pair("rms", m.err_rms_m[0], m.err_rms_m[1])
                                    .add_pair("pp", m.err_pp_m[0], m.err_pp_m[1])
                                    .str())
      .add_pair("max_abs_u_run_V", m.max_abs_u_V[0], m.max_abs_u_V[1])
      .raw("saturation", JsonObject()
                             .add("u_limit_V", o.metrics.u_limit_V)
                             .raw("rows", pair_json(m.saturated_rows))
                             .add_pair("time_s", m.saturated_s[0], m.saturated_s[1])
                             .add("rows_any", static_cast<unsigned long long>(m.saturated_rows_any))
                             .add("time_any_s", m.saturated_any_s)
                             .str());
  if (m.has_timing) {
    JsonObject t;
    t.raw("wake_latency_us", timing_json(m.latency_us))
        .raw("exec_us", timing_json(m.exec_us))
        .add("max_busy_us", m.max_busy_us)
        .add("overrun_rows", static_cast<unsigned long long>(m.overrun_rows));
    if (m.tick_step == 1) {
      t.add("missing_ticks", static_cast<unsigned long long>(m.missing_ticks))
          .add("gaps", static_cast<unsigned long long>(m.gaps))
          .add("missing_after_overrun", static_cast<unsigned long long>(m.missing_after_overrun))
          .add("missing_other", static_cast<unsigned long long>(m.missing_other));
    }
    j.raw("timing_from_csv", t.str());
  }
  if (r.summary) {
    const DaemonSummary& s = *r.summary;
    JsonObject t;
    t.add("file", s.path);
    const auto opt = [&](const char* k, const std::optional<unsigned long long>& v) {
      if (v) t.add(k, *v);
    };
    opt("ticks_run", s.ticks_run);
    opt("overruns", s.overruns);
    opt("missed_periods", s.missed_periods);
    opt("telemetry_dropped", s.telemetry_dropped);
    opt("telemetry_rows", s.telemetry_rows);
    if (s.latency_us) t.raw("wake_latency_us", timing_json(*s.latency_us));
    if (s.exec_us) t.raw("exec_us", timing_json(*s.exec_us));
    if (s.contour_pp_m) t.add("contour_pp_m", *s.contour_pp_m);
    if (s.contour_rms_m) t.add("contour_rms_m", *s.contour_rms_m);
    j.raw("daemon_summary", t.str());
  }
  std::string figs = "[";
  for (std::size_t i = 0; i < r.figures.size(); ++i) {
    figs += (i ? ",\"" : "\"") + json_escape(r.figures[i]) + "\"";
  }
  j.raw("figures", figs + "]");
  return j.str();
}

// ---- data files and the gnuplot script --------------------------------------------------------

// DIR/LABEL.dat: the Running rows, t y1 y2 yd1 yd2 e1 e2 u1 u2 ec (errors in mm).
void write_run_data(const fs::path& file, const Run& r) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(file.c_str(), "w"), &std::fclose);
  if (!f) throw std::runtime_error(file.string() + ": cannot write");
  std::fprintf(f.get(),
               "# %s: Running rows. t[s] y1[m] y2[m] yd1[m] yd2[m] e1=yd1-y1[mm] e2=yd2-y2[mm] "
               "u1[V] u2[V] ec[mm]\n",
               r.path.c_str());
  for (const TickRecord& t : r.tel.rows) {
    if (t.state != LoopState::kRunning) continue;
    std::fprintf(f.get(), "%.6f %.9g %.9g %.9g %.9g %.9g %.9g %.6g %.6g %.9g\n", t.t_s, t.y[0],
                 t.y[1], t.yd[0], t.yd[1], (t.yd[0] - t.y[0]) * 1e3, (t.yd[1] - t.y[1]) * 1e3,
                 t.u[0], t.u[1], t.ec_m * 1e3);
  }
}

// DIR/LABEL-timing.dat (time since the first row, latency, execution) and the latency
// histogram DIR/LABEL-latency-hist.dat.
void write_timing_data(const fs::path& dir, const Run& r) {
  const std::string base = r.label;
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(
      std::fopen((dir / (base + "-timing.dat")).c_str(), "w"), &std::fclose);
  if (!f) throw std::runtime_error((dir / (base + "-timing.dat")).string() + ": cannot write");
  std::fprintf(f.get(), "# %s: time since the first row [s], wake latency [us], exec [us]\n",
               r.path.c_str());
  std::map<long, std::uint64_t> lat;
  const double t_per_tick = r.m.period_s;
  for (const TickRecord& t : r.tel.rows) {
    std::fprintf(f.get(), "%.6f %.3f %.3f\n",
                 static_cast<double>(t.tick - r.m.first_tick) * t_per_tick,
                 static_cast<double>(t.wake_latency_us), static_cast<double>(t.exec_us));
    ++lat[static_cast<long>(std::floor(std::max(0.0f, t.wake_latency_us)))];
  }
  const fs::path hist_file = dir / (base + "-latency-hist.dat");
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> h(std::fopen(hist_file.c_str(), "w"),
                                                    &std::fclose);
  if (!h) throw std::runtime_error(hist_file.string() + ": cannot write");
  std::fprintf(h.get(), "# wake-up latency: bin centre [us] (1 us bins), rows\n");
  for (const auto& [bin, n] : lat) {
    std::fprintf(h.get(), "%.1f %llu\n", static_cast<double>(bin) + 0.5,
                 static_cast<unsigned long long>(n));
  }
}

std::string run_title(const Run& r) {
  return r.label + " (" + r.m.controller + (r.m.has_timing ? ", armctld" : ", simulate") + ")";
}

// A y range that shows the errors after the settle time (with a margin), clipping the start
// transient, which is tens of millimetres and would flatten everything else.
std::string settled_yrange(double lo_mm, double hi_mm) {
  if (!std::isfinite(lo_mm) || !std::isfinite(hi_mm)) return "set autoscale y\n";
  const double span = std::max(hi_mm - lo_mm, 1e-3);
  return strf("set yrange [%.6g:%.6g]\n", lo_mm - 0.25 * span, hi_mm + 0.25 * span);
}

// Post-settle min and max of a column, in the units plotted (mm).
std::pair<double, double> settled_span(const Run& r, double settle_s, int which) {
  double lo = kInf, hi = -kInf;
  for (const TickRecord& t : r.tel.rows) {
    if (t.state != LoopState::kRunning || t.t_s < settle_s) continue;
    const double v = which < 2 ? (t.yd[which] - t.y[which]) * 1e3 : t.ec_m * 1e3;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  return {lo, hi};
}

std::string per_run_script(Run& r, const ReportOptions& o, const std::string& colour) {
  const std::string dat = gp_quote(r.label + ".dat");
  const double settle = o.metrics.settle_s;
  std::string s;
  s += "\n# ---- " + r.label + " (" + r.path + ")\n";
  // Cartesian path (Figs. 3, 6).
  r.figures.push_back(r.label + "-path.png");
  s += "reset\nset grid\nset key outside right top box\n";
  s += "set output " + gp_quote(r.figures.back()) + "\n";
  s += "set title " + gp_quote(run_title(r) + ": Cartesian path (cf. paper Figs. 3 and 6)") +
       " noenhanced\n";
  s += "set xlabel 'y_1 [m]'\nset ylabel 'y_2 [m]'\nset size ratio -1\n";
  s += "plot " + dat + " using 2:3 with lines lw 1.5 lc rgb '" + colour +
       "' title 'measured y = h(q)', \\\n"
       "     '' using 4:5 with lines lw 1.5 dt 2 lc rgb '#000000' title 'desired y_d(t), (49)', "
       "\\\n"
       "     '' every ::0::0 using 2:3 with points pt 7 ps 1.5 lc rgb '#000000' title "
       "'start y(0)'\n";
  s += "set size noratio\n";

  // Cartesian errors (Figs. 4, 7).
  r.figures.push_back(r.label + "-errors.png");
  s += "reset\nset grid\nset key outside right top box\n";
  s += "set output " + gp_quote(r.figures.back()) + "\n";
  s +=
      "set multiplot layout 2,1 title " +
      gp_quote(run_title(r) + strf(": Cartesian errors y_d - y (cf. Figs. 4 and 7); y range fitted "
                                   "to t >= %g s, start transient clipped",
                                   settle)) +
      " noenhanced\n";
  s += "set xlabel 't [s]'\n";
  s += strf("set arrow 1 from %g, graph 0 to %g, graph 1 nohead dt 3 lc rgb '#555555'\n", settle,
            settle);
  for (int j = 0; j < 2; ++j) {
    const auto [lo, hi] = settled_span(r, settle, j);
    s += settled_yrange(lo, hi);
    s += strf("set ylabel 'y_{d%d} - y_%d [mm]'\n", j + 1, j + 1);
    s += "plot " + dat +
         strf(
             " using 1:%d with lines lw 1.2 lc rgb '%s' title 'axis %d error', "
             "1/0 with lines dt 3 lc rgb '#555555' title 'settle time %g s'\n",
             6 + j, kAxisColours[j], j + 1, settle);
  }
  s += "unset multiplot\n";

  // Voltages (Figs. 5, 8).
  r.figures.push_back(r.label + "-voltages.png");
  const double lim = o.metrics.u_limit_V;
  const bool show_limit = std::max(r.m.max_abs_u_V[0], r.m.max_abs_u_V[1]) >= 0.5 * lim;
  s += "reset\nset grid\nset key outside right top box\n";
  s += "set output " + gp_quote(r.figures.back()) + "\n";
  s += "set multiplot layout 2,1 title " +
       gp_quote(run_title(r) + ": applied voltages (cf. Figs. 5 and 8)" +
                (show_limit ? "" : strf("; limit +-%g V off scale", lim))) +
       " noenhanced\n";
  s += "set xlabel 't [s]'\n";
  if (show_limit) s += strf("set yrange [%g:%g]\n", -1.15 * lim, 1.15 * lim);
  for (int j = 0; j < 2; ++j) {
    s += strf("set ylabel 'u_%d [V]'\n", j + 1);
    s += "plot " + dat +
         strf(" using 1:%d with lines lw 1 lc rgb '%s' title 'u_%d (D/A output)'", 8 + j,
              kAxisColours[j], j + 1);
    if (show_limit) {
      s += strf(
          ", %g with lines lw 1.5 dt 2 lc rgb '#000000' title 'limit +-%g V', -%g with lines "
          "lw 1.5 dt 2 lc rgb '#000000' notitle",
          lim, lim, lim);
    }
    s += "\n";
  }
  s += "unset multiplot\n";

  if (r.m.has_timing) {
    // Wake-up latency histogram (log scale) and execution time over the run.
    r.figures.push_back(r.label + "-latency.png");
    s += "reset\nset grid\nset key top right box opaque\n";
    s += "set output " + gp_quote(r.figures.back()) + "\n";
    s += "set title " +
         gp_quote(run_title(r) +
                  strf(": wake-up latency histogram, 1 us bins (p50 %.0f, p99 %.0f, max %.0f us)",
                       r.m.latency_us.p50_us, r.m.latency_us.p99_us, r.m.latency_us.max_us)) +
         " noenhanced\n";
    s += "set xlabel 'wake-up latency (wake time - deadline) [us]'\nset ylabel 'ticks per 1 us "
         "bin'\n";
    s += "set logscale y\nset yrange [0.8:*]\n";
    s += "plot " + gp_quote(r.label + "-latency-hist.dat") +
         " using 1:2 with impulses lw 2 lc rgb '" + colour +
         "' title 'wake-up latency (rows per 1 us bin)'\n";

    r.figures.push_back(r.label + "-exec.png");
    const double period_us = r.m.period_s * 1e6;
    const bool show_period = r.m.exec_us.max_us >= 0.5 * period_us;
    s += "reset\nset grid\nset key top right box opaque\n";
    s += "set output " + gp_quote(r.figures.back()) + "\n";
    s += "set title " +
         gp_quote(run_title(r) + strf(": execution time per tick (p99 %.0f us, max %.0f us, "
                                      "period %.0f us)",
                                      r.m.exec_us.p99_us, r.m.exec_us.max_us, period_us)) +
         " noenhanced\n";
    s += "set xlabel 'time since the first row [s]'\nset ylabel 'execution time [us]'\n";
    s += "plot " + gp_quote(r.label + "-timing.dat") + " using 1:3 with lines lw 1 lc rgb '" +
         colour + "' title 'exec (wake to end of tick)'";
    if (show_period) {
      s += strf(", %g with lines dt 2 lc rgb '#000000' title 'period T'", period_us);
    }
    s += "\n";
  }
  return s;
}

std::string overlay_script(const std::vector<Run>& runs, const Overlay& ov, const ReportOptions& o,
                           const std::string& figure) {
  const double settle = o.metrics.settle_s;
  double lo = kInf, hi = -kInf;
  for (const std::size_t i : ov.runs) {
    const auto [a, b] = settled_span(runs[i], settle, 2);
    lo = std::min(lo, a);
    hi = std::max(hi, b);
  }
  // The legend below the plot, in a margin sized for its rows (gnuplot's own "key below"
  // overlaps the x label).
  std::string s = "\n# ---- overlay " + figure + "\nreset\nset grid\n";
  s += strf("set key at screen 0.5, screen 0.01 center bottom box\nset bmargin %zu\n",
            ov.runs.size() + 6);
  s += "set output " + gp_quote(figure) + "\n";
  s += "set title " +
       gp_quote(strf("Contouring error e_C(t) (cf. paper Fig. 9)%s%s; y range fitted to t >= %g s",
                     ov.name.empty() ? "" : ": ", ov.name.c_str(), settle)) +
       " noenhanced\n";
  s += "set xlabel 't [s]'\nset ylabel 'e_C = r_0 - |y - y_c| [mm]'\n";
  s += settled_yrange(lo, hi);
  s += strf("set arrow 1 from %g, graph 0 to %g, graph 1 nohead dt 3 lc rgb '#555555'\n", settle,
            settle);
  s += "plot ";
  for (std::size_t k = 0; k < ov.runs.size(); ++k) {
    const Run& r = runs[ov.runs[k]];
    const std::string colour = kColours[ov.runs[k] % std::size(kColours)];
    s += (k ? ", \\\n     " : "") + gp_quote(r.label + ".dat") +
         " using 1:10 with lines lw 1.2 lc rgb '" + colour + "' title " +
         gp_quote(strf("%s (%s): p-p %.3f mm, rms %.3f mm", r.label.c_str(), r.m.controller.c_str(),
                       r.m.contour_pp_m * 1e3, r.m.contour_rms_m * 1e3)) +
         " noenhanced";
  }
  s += strf(", \\\n     1/0 with lines dt 3 lc rgb '#555555' title 'settle time %g s'\n", settle);
  return s;
}

// Runs gnuplot on DIR/plots.gp with DIR as its working directory; its output goes to
// DIR/gnuplot.log. ARMCTL_GNUPLOT overrides the program. Returns an error text or "".
std::string run_gnuplot(const fs::path& dir) {
  const char* env = std::getenv("ARMCTL_GNUPLOT");
  const std::string prog = env && *env ? env : "gnuplot";
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) return std::string("fork: ") + std::strerror(errno);
  if (pid == 0) {
    if (chdir(dir.c_str()) != 0) _exit(126);
    const int fd = open("gnuplot.log", O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
      close(fd);
    }
    execlp(prog.c_str(), prog.c_str(), "plots.gp", static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return std::string("waitpid: ") + std::strerror(errno);
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return "";
  if (WIFEXITED(status) && WEXITSTATUS(status) == 127) {
    return prog + ": not found (install gnuplot: apt-get install -y gnuplot-nox, or scripts/setup)";
  }
  std::string log;
  std::ifstream in(dir / "gnuplot.log");
  std::string line;
  while (std::getline(in, line)) log += "\n  " + line;
  return prog + " failed (" + (dir / "gnuplot.log").string() + "):" + log;
}

// ---- report.md -----------------------------------------------------------------------------

std::string mm(double m_value) {
  return std::isfinite(m_value) ? strf("%.4f", m_value * 1e3) : std::string("n/a");
}

std::string markdown(const std::vector<Run>& runs, const std::vector<std::string>& overlays,
                     const ReportOptions& o) {
  std::ostringstream md;
  md << "# armctl report\n\n";
  md << strf(
      "Telemetry of %zu run(s). Contouring and Cartesian errors count the Running rows "
      "with t >= %g s (the definition of ContourStats, which `armctl simulate --json` and "
      "armctld use); saturation is |u_i| >= %g V - 1e-9 over every row.\n\n",
      runs.size(), o.metrics.settle_s, o.metrics.u_limit_V);
  md << "| | ";
  for (const Run& r : runs) md << r.label << " | ";
  md << "\n|---|";
  for (std::size_t i = 0; i < runs.size(); ++i) md << "---:|";
  md << "\n";
  const auto row = [&](const std::string& name, auto cell) {
    md << "| " << name << " | ";
    for (const Run& r : runs) md << cell(r) << " | ";
    md << "\n";
  };
  row("file", [](const Run& r) { return "`" + r.path + "`"; });
  row("controller (inferred)", [](const Run& r) { return r.m.controller; });
  row("source", [](const Run& r) { return std::string(r.m.has_timing ? "armctld" : "simulate"); });
  row("rows / tick step", [](const Run& r) {
    return strf("%zu / %llu", r.m.rows, static_cast<unsigned long long>(r.m.tick_step));
  });
  row("period T [ms]", [](const Run& r) {
    return strf("%g%s", r.m.period_s * 1e3, r.m.period_inferred ? "" : " (assumed)");
  });
  row("Running [s]", [](const Run& r) { return strf("%.3f", r.m.running_s); });
  row("final state / fault", [](const Run& r) {
    return std::string(to_string(r.m.final_state)) +
           (r.m.fault == FaultCode::kNone
                ? ""
                : strf(" / %s at t = %.3f s", to_string(r.m.fault), r.m.fault_t_s));
  });
  row("**contour p-p [mm]**", [](const Run& r) { return "**" + mm(r.m.contour_pp_m) + "**"; });
  row("contour RMS [mm]", [](const Run& r) { return mm(r.m.contour_rms_m); });
  row("contour p-p of the true position [mm] (sim)",
      [](const Run& r) { return mm(r.m.contour_true_pp_m); });
  row("samples after settle", [](const Run& r) {
    return std::to_string(static_cast<unsigned long long>(r.m.contour_samples));
  });
  for (int j = 0; j < 2; ++j) {
    row(strf("max abs(y_d%d - y%d) [mm]", j + 1, j + 1),
        [j](const Run& r) { return mm(r.m.err_max_abs_m[j]); });
    row(strf("RMS (y_d%d - y%d) [mm]", j + 1, j + 1),
        [j](const Run& r) { return mm(r.m.err_rms_m[j]); });
  }
  row("max abs(u) after settle [V]",
      [](const Run& r) { return strf("%.4f", r.m.max_abs_u_settled_V); });
  row("max abs(u1), abs(u2), whole run [V]",
      [](const Run& r) { return strf("%.4f, %.4f", r.m.max_abs_u_V[0], r.m.max_abs_u_V[1]); });
  row(strf("time in saturation u1, u2 [s] (>= %g V)", o.metrics.u_limit_V),
      [](const Run& r) { return strf("%.3f, %.3f", r.m.saturated_s[0], r.m.saturated_s[1]); });
  const bool any_timing =
      std::any_of(runs.begin(), runs.end(), [](const Run& r) { return r.m.has_timing; });
  if (any_timing) {
    const auto t = [](const TimingSummary& s) {
      return strf("%.0f / %.0f / %.0f / %.0f / %.1f", s.p50_us, s.p99_us, s.p999_us, s.max_us,
                  s.mean_us);
    };
    row("wake latency p50/p99/p99.9/max/mean [us] (CSV)",
        [&](const Run& r) { return r.m.has_timing ? t(r.m.latency_us) : std::string("-"); });
    row("execution p50/p99/p99.9/max/mean [us] (CSV)",
        [&](const Run& r) { return r.m.has_timing ? t(r.m.exec_us) : std::string("-"); });
    row("overruns: rows with latency + exec >= T (CSV)", [](const Run& r) {
      return r.m.has_timing ? std::to_string(static_cast<unsigned long long>(r.m.overrun_rows))
                            : std::string("-");
    });
    row("ticks missing from the CSV (after an overrun / other)", [](const Run& r) {
      if (!r.m.has_timing) return std::string("-");
      if (r.m.tick_step != 1) return std::string("n/a (decimated)");
      return strf("%llu (%llu / %llu)", static_cast<unsigned long long>(r.m.missing_ticks),
                  static_cast<unsigned long long>(r.m.missing_after_overrun),
                  static_cast<unsigned long long>(r.m.missing_other));
    });
    const auto from_summary = [](const Run&, const std::optional<unsigned long long>& v) {
      return v ? std::to_string(*v) : std::string("-");
    };
    const bool any_summary =
        std::any_of(runs.begin(), runs.end(), [](const Run& r) { return r.summary.has_value(); });
    if (any_summary) {
      row("overruns (daemon summary)", [&](const Run& r) {
        return r.summary ? from_summary(r, r.summary->overruns) : std::string("-");
      });
      row("missed periods (daemon summary)", [&](const Run& r) {
        return r.summary ? from_summary(r, r.summary->missed_periods) : std::string("-");
      });
      row("telemetry dropped (daemon summary)", [&](const Run& r) {
        return r.summary ? from_summary(r, r.summary->telemetry_dropped) : std::string("-");
      });
      row("wake latency p50/p99/p99.9/max [us] (daemon, every tick)", [&](const Run& r) {
        if (!r.summary || !r.summary->latency_us) return std::string("-");
        const TimingSummary& s = *r.summary->latency_us;
        return strf("%.0f / %.0f / %.0f / %.0f", s.p50_us, s.p99_us, s.p999_us, s.max_us);
      });
    }
    md << "\nTiming from the CSV covers only the rows in the file. An overrun in the daemon is "
          "exactly a row with latency + exec >= T; the periods it skips show as a tick-number "
          "gap right after that row, and a telemetry drop (ring full) as any other gap. With "
          "decimation the CSV cannot tell either. The daemon's own counters are in its "
          "`--summary` JSON (pass it with `--summary`).\n";
  }
  md << "\n## Figures\n\n";
  for (const std::string& f : overlays) md << "![" << f << "](" << f << ")\n\n";
  for (const Run& r : runs) {
    md << "### " << r.label << "\n\n";
    for (const std::string& f : r.figures) md << "![" << f << "](" << f << ")\n\n";
  }
  return md.str();
}

void write_text(const fs::path& file, const std::string& text) {
  std::ofstream f(file);
  f << text;
  if (!f) throw std::runtime_error(file.string() + ": cannot write");
}

}  // namespace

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

int report_main(const std::vector<std::string>& argv) {
  const Args args(argv,
                  {"--out", "--settle", "--u-limit", "--period", "--labels", "--summary",
                   "--overlay", "--size"},
                  {"--no-plots", "--json"}, kMaxRuns);
  if (args.positional().empty()) {
    throw UsageError("expected one or more telemetry files (armctl report RUN.csv ... --out DIR)");
  }
  const auto out = args.get("--out");
  if (!out || out->empty()) throw UsageError("--out: expected the report directory (--out DIR)");
  ReportOptions o;
  o.out = *out;
  o.metrics.settle_s = args.positive("--settle", true).value_or(2.0);
  o.metrics.u_limit_V = number_flag(args, "--u-limit", 10.0, "a positive voltage [V]");
  o.metrics.period_s = number_flag(args, "--period", 0.0, "a positive sampling period [s]");
  o.plots = !args.has("--no-plots");
  if (const auto s = args.get("--size"); s && !parse_size(*s, o.width, o.height)) {
    throw UsageError("--size: expected WIDTHxHEIGHT in pixels (100..10000), got '" + *s + "'");
  }

  const std::vector<std::string>& files = args.positional();
  std::vector<std::string> labels;
  if (const auto l = args.get("--labels")) {
    labels = split(*l, ',');
    if (labels.size() != files.size()) {
      throw UsageError("--labels: expected " + std::to_string(files.size()) +
                       " comma-separated labels (one per file), got " +
                       std::to_string(labels.size()));
    }
  }
  std::vector<std::string> summaries;
  if (const auto s = args.get("--summary")) {
    summaries = split(*s, ',');
    if (summaries.size() > files.size()) {
      throw UsageError(
          "--summary: more files than telemetry files (give them in the same "
          "order, an empty entry for a run without one)");
    }
  }

  std::vector<Run> runs(files.size());
  std::set<std::string> used;
  for (std::size_t i = 0; i < files.size(); ++i) {
    Run& r = runs[i];
    r.path = files[i];
    try {
      r.tel = read_telemetry_csv(files[i]);
    } catch (const std::runtime_error& e) {
      throw UsageError(e.what());
    }
    for (const std::string& w : r.tel.warnings)
      std::fprintf(stderr, "armctl report: warning: %s\n", w.c_str());
    std::string label =
        file_safe_label(labels.empty() ? fs::path(files[i]).stem().string() : labels[i]);
    if (used.count(label)) {
      if (!labels.empty()) throw UsageError("--labels: '" + label + "' is given twice");
      for (int n = 2;; ++n) {
        if (!used.count(label + "-" + std::to_string(n))) {
          label += "-" + std::to_string(n);
          break;
        }
      }
    }
    used.insert(label);
    r.label = label;
    RunMetricsOptions mo = o.metrics;
    mo.timing_columns = r.tel.has_timing;
    r.m = compute_run_metrics(r.tel.rows, mo);
    if (i < summaries.size() && !summaries[i].empty()) r.summary = read_summary(summaries[i]);
  }

  std::vector<Overlay> overlays{{"", {}}};
  for (std::size_t i = 0; i < runs.size(); ++i) overlays[0].runs.push_back(i);
  if (const auto spec = args.get("--overlay")) {
    // NAME:LABEL,LABEL[;NAME:LABEL,...]
    for (const std::string& part : split(*spec, ';')) {
      const auto colon = part.find(':');
      if (colon == std::string::npos || colon == 0) {
        throw UsageError("--overlay: expected NAME:LABEL,LABEL[;NAME:...], got '" + part + "'");
      }
      Overlay ov{file_safe_label(part.substr(0, colon)), {}};
      for (const std::string& l : split(part.substr(colon + 1), ',')) {
        const auto it =
            std::find_if(runs.begin(), runs.end(), [&](const Run& r) { return r.label == l; });
        if (it == runs.end()) throw UsageError("--overlay: no run labelled '" + l + "'");
        ov.runs.push_back(static_cast<std::size_t>(it - runs.begin()));
      }
      overlays.push_back(ov);
    }
  }

  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec) throw UsageError("--out: cannot create " + o.out.string() + ": " + ec.message());

  // Data files and the script first, then the metrics, then the figures (so that report.md and
  // report.json exist even if gnuplot is missing).
  std::string gp = strf(
      "# armctl report: draws the figures from the .dat files beside this script.\n"
      "set terminal pngcairo size %d,%d enhanced font 'Sans,11' linewidth 1.2\n"
      "set encoding utf8\n",
      o.width, o.height);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    write_run_data(o.out / (runs[i].label + ".dat"), runs[i]);
    if (runs[i].m.has_timing) write_timing_data(o.out, runs[i]);
    gp += per_run_script(runs[i], o, kColours[i % std::size(kColours)]);
  }
  std::vector<std::string> overlay_figures;
  for (const Overlay& ov : overlays) {
    overlay_figures.push_back(ov.name.empty() ? "contour.png" : "contour-" + ov.name + ".png");
    gp += overlay_script(runs, ov, o, overlay_figures.back());
  }
  write_text(o.out / "plots.gp", gp);

  JsonObject top;
  top.add("settle_s", o.metrics.settle_s).add("u_limit_V", o.metrics.u_limit_V);
  std::string list = "[";
  for (std::size_t i = 0; i < runs.size(); ++i) list += (i ? "," : "") + run_json(runs[i], o);
  top.raw("runs", list + "]");
  std::string figs = "[";
  for (std::size_t i = 0; i < overlay_figures.size(); ++i) {
    figs += (i ? ",\"" : "\"") + json_escape(overlay_figures[i]) + "\"";
  }
  top.raw("overlays", figs + "]");
  top.add("plots", o.plots);
  write_text(o.out / "report.json", top.str() + "\n");
  write_text(o.out / "report.md", markdown(runs, overlay_figures, o));

  if (args.has("--json")) {
    std::cout << top.str() << "\n";
  } else {
    std::printf("%-24s %-20s %14s %14s %10s %8s\n", "run", "controller", "contour p-p [m]",
                "contour rms [m]", "max|u| [V]", "fault");
    for (const Run& r : runs) {
      std::printf("%-24s %-20s %14.6f %14.6f %10.3f %8s\n", r.label.c_str(), r.m.controller.c_str(),
                  r.m.contour_pp_m, r.m.contour_rms_m,
                  std::max(r.m.max_abs_u_V[0], r.m.max_abs_u_V[1]),
                  r.m.fault == FaultCode::kNone ? "none" : "yes");
    }
  }
  if (!o.plots) {
    if (!args.has("--json"))
      std::printf("wrote %s/report.md, report.json (no plots)\n", o.out.c_str());
    return 0;
  }
  const std::string err = run_gnuplot(o.out);
  if (!err.empty()) {
    std::fprintf(stderr, "armctl report: %s\n", err.c_str());
    return 1;
  }
  std::size_t n = overlay_figures.size();
  for (const Run& r : runs) n += r.figures.size();
  if (!args.has("--json")) {
    std::printf("wrote %s/report.md, report.json and %zu figures\n", o.out.c_str(), n);
  }
  return 0;
}

}  // namespace armctl
