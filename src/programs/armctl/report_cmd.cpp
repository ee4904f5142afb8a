#include "programs/armctl/report_cmd.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "analysis/report.h"
#include "programs/cli.h"
#include "protocol/json.h"

namespace armctl {

namespace {

namespace fs = std::filesystem;

constexpr std::size_t kMaxRuns = 64;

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

int report_command(const std::vector<std::string>& argv) {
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
    gp += per_run_script(runs[i], o, run_colour(i));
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

}  // namespace

int report_main(const std::vector<std::string>& argv) {
  try {
    return report_command(argv);
  } catch (const AnalysisError& e) {
    throw UsageError(e.what());
  }
}

}  // namespace armctl
