// The report's figures: gnuplot data files and script (pngcairo), and running gnuplot.
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "analysis/report.h"
#include "base/error.h"
#include "config/output_file.h"
#include "runtime/telemetry_columns.h"

namespace armctl {

namespace fs = std::filesystem;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                                    "#9467bd", "#8c564b", "#e377c2", "#17becf"};
constexpr const char* kAxisColours[] = {"#1f77b4", "#d62728"};

// A gnuplot single-quoted string (a quote is written twice).
std::string gp_quote(const std::string& s) {
  std::string out = "'";
  for (const char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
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

}  // namespace

std::string strf(const char* f, ...) {
  char buf[1024];
  va_list ap;
  va_start(ap, f);
  std::vsnprintf(buf, sizeof buf, f, ap);
  va_end(ap);
  return buf;
}

const char* run_colour(std::size_t i) { return kColours[i % std::size(kColours)]; }

// ---- data files and the gnuplot script --------------------------------------------------------

// DIR/LABEL.dat: the Running rows, t y1 y2 yd1 yd2 e1 e2 u1 u2 ec (errors in mm).
// The columns copied from the telemetry take their labels from its table
// (runtime/telemetry_columns.h); the errors and ec, in mm, are the file's own.
void write_run_data(const fs::path& file, const Run& r) {
  OutputFile out(file.string());
  if (!out.ok()) throw Error(out.error());
  std::FILE* f = out.stream();
  // "y1[m]": a column copied as it is, named as in the telemetry, with its unit.
  const auto label = [](std::size_t column) {
    const TelemetryColumn& c = kTelemetryColumns[column];
    return std::string(c.name) + "[" + std::string(c.unit) + "]";
  };
  constexpr std::size_t kT = telemetry_column_index("t"), kY1 = telemetry_column_index("y1"),
                        kY2 = telemetry_column_index("y2"), kYd1 = telemetry_column_index("yd1"),
                        kYd2 = telemetry_column_index("yd2"), kU1 = telemetry_column_index("u1"),
                        kU2 = telemetry_column_index("u2");
  const std::string columns = label(kT) + " " + label(kY1) + " " + label(kY2) + " " + label(kYd1) +
                              " " + label(kYd2) + " e1=yd1-y1[mm] e2=yd2-y2[mm] " + label(kU1) +
                              " " + label(kU2) + " ec[mm]";
  std::fprintf(f, "# %s: Running rows. %s\n", r.path.c_str(), columns.c_str());
  for (const TickRecord& t : r.tel.rows) {
    if (t.state != LoopState::kRunning) continue;
    std::fprintf(f, "%.6f %.9g %.9g %.9g %.9g %.9g %.9g %.6g %.6g %.9g\n", t.t_s, t.y[0], t.y[1],
                 t.yd[0], t.yd[1], (t.yd[0] - t.y[0]) * 1e3, (t.yd[1] - t.y[1]) * 1e3, t.u[0],
                 t.u[1], t.ec_m * 1e3);
  }
  if (!out.commit()) throw Error(out.error());
}

// DIR/LABEL-timing.dat (time since the first row, latency, execution) and the latency
// histogram DIR/LABEL-latency-hist.dat.
void write_timing_data(const fs::path& dir, const Run& r) {
  const std::string base = r.label;
  OutputFile timing((dir / (base + "-timing.dat")).string());
  if (!timing.ok()) throw Error(timing.error());
  std::FILE* f = timing.stream();
  std::fprintf(f, "# %s: time since the first row [s], wake latency [us], exec [us]\n",
               r.path.c_str());
  std::map<long, std::uint64_t> lat;
  const double t_per_tick = r.m.period_s;
  for (const TickRecord& t : r.tel.rows) {
    std::fprintf(f, "%.6f %.3f %.3f\n", static_cast<double>(t.tick - r.m.first_tick) * t_per_tick,
                 static_cast<double>(t.wake_latency_us), static_cast<double>(t.exec_us));
    ++lat[static_cast<long>(std::floor(std::max(0.0f, t.wake_latency_us)))];
  }
  if (!timing.commit()) throw Error(timing.error());
  OutputFile hist((dir / (base + "-latency-hist.dat")).string());
  if (!hist.ok()) throw Error(hist.error());
  std::fprintf(hist.stream(), "# wake-up latency: bin centre [us] (1 us bins), rows\n");
  for (const auto& [bin, n] : lat) {
    std::fprintf(hist.stream(), "%.1f %llu\n", static_cast<double>(bin) + 0.5,
                 static_cast<unsigned long long>(n));
  }
  if (!hist.commit()) throw Error(hist.error());
}

namespace {

// Adds DIR/LABEL-SUFFIX.png to the run's figures and starts its script: reset, grid, the key
// where `key` puts it, the output file.
std::string start_figure(Run& r, const std::string& suffix, const char* key) {
  r.figures.push_back(r.label + suffix);
  return std::string("reset\nset grid\nset key ") + key + "\nset output " +
         gp_quote(r.figures.back()) + "\n";
}

// Cartesian path (Figs. 3, 6).
std::string path_figure(Run& r, const std::string& dat, const std::string& colour) {
  std::string s = start_figure(r, "-path.png", "outside right top box");
  s += "set title " + gp_quote(run_title(r) + ": Cartesian path (cf. paper Figs. 3 and 6)") +
       " noenhanced\n";
  s += "set xlabel 'y_1 [m]'\nset ylabel 'y_2 [m]'\nset size ratio -1\n";
  s += "plot " + dat + " using 2:3 with lines lw 1.5 lc rgb '" + colour +
       "' title 'measured y = h(q)', \\\n"
       "     '' using 4:5 with lines lw 1.5 dt 2 lc rgb '#000000' title 'desired path y_d(t)', "
       "\\\n"
       "     '' every ::0::0 using 2:3 with points pt 7 ps 1.5 lc rgb '#000000' title "
       "'start y(0)'\n";
  s += "set size noratio\n";
  return s;
}

// Cartesian errors (Figs. 4, 7), the y range fitted to t >= settle [s].
std::string errors_figure(Run& r, const std::string& dat, double settle) {
  std::string s = start_figure(r, "-errors.png", "outside right top box");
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
  return s;
}

// Voltages (Figs. 5, 8); the limit lim [V] drawn when the run comes within half of it.
std::string voltages_figure(Run& r, const std::string& dat, double lim) {
  std::string s = start_figure(r, "-voltages.png", "outside right top box");
  const bool show_limit = std::max(r.m.max_abs_u_V[0], r.m.max_abs_u_V[1]) >= 0.5 * lim;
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
  return s;
}

// Wake-up latency histogram (log scale), a daemon run's.
std::string latency_figure(Run& r, const std::string& colour) {
  std::string s = start_figure(r, "-latency.png", "top right box opaque");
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
  return s;
}

// Execution time over the run, a daemon run's; the period T drawn when exec comes within half.
std::string exec_figure(Run& r, const std::string& colour) {
  std::string s = start_figure(r, "-exec.png", "top right box opaque");
  const double period_us = r.m.period_s * 1e6;
  const bool show_period = r.m.exec_us.max_us >= 0.5 * period_us;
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
  return s;
}

}  // namespace

std::string per_run_script(Run& r, const ReportOptions& o, const std::string& colour) {
  const std::string dat = gp_quote(r.label + ".dat");
  std::string s;
  s += "\n# ---- " + r.label + " (" + r.path + ")\n";
  s += path_figure(r, dat, colour);
  s += errors_figure(r, dat, o.metrics.settle_s);
  s += voltages_figure(r, dat, o.metrics.u_limit_V);
  if (r.m.has_timing) {
    s += latency_figure(r, colour);
    s += exec_figure(r, colour);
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
// DIR/gnuplot.log. ARMCTL_GNUPLOT overrides the program. Returns what went wrong, if anything.
std::optional<std::string> run_gnuplot(const fs::path& dir) {
  const char* env = std::getenv("ARMCTL_GNUPLOT");
  const std::string prog = env && *env ? env : "gnuplot";
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) return std::string("fork: ") + std::strerror(errno);
  if (pid == 0) {
    if (chdir(dir.c_str()) != 0) _exit(126);
    const int fd = open("gnuplot.log", O_WRONLY | O_CREAT | O_TRUNC | O_NOFOLLOW, 0644);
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
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return std::nullopt;
  if (WIFEXITED(status) && WEXITSTATUS(status) == 127) {
    return prog + ": not found (install gnuplot: apt-get install -y gnuplot-nox, or scripts/setup)";
  }
  std::string log;
  std::ifstream in(dir / "gnuplot.log");
  std::string line;
  while (std::getline(in, line)) log += "\n  " + line;
  return prog + " failed (" + (dir / "gnuplot.log").string() + "):" + log;
}

}  // namespace armctl
