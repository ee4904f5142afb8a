#include "commands/report_cmd.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>

#include "analysis/report.h"
#include "base/json.h"
#include "cli/cli.h"
#include "runtime/metrics.h"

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

struct ReportFlags {
  std::vector<std::string> files;
  std::optional<std::string> out, labels, summary, overlay, size;
  std::optional<double> settle_s, u_limit_V, period_s;
  bool no_plots = false, json = false;
};

ReportOptions report_options(const ReportFlags& f) {
  if (!f.out || f.out->empty())
    throw UsageError("--out: expected the report directory (--out DIR)");
  ReportOptions o;
  o.out = *f.out;
  o.metrics.settle_s = f.settle_s.value_or(kDefaultSettleS);
  o.metrics.u_limit_V = f.u_limit_V.value_or(10.0);
  o.metrics.period_s = f.period_s.value_or(0.0);
  o.plots = !f.no_plots;
  if (f.size && !parse_size(*f.size, o.width, o.height)) {
    throw UsageError("--size: expected WIDTHxHEIGHT in pixels (100..10000), got '" + *f.size + "'");
  }
  return o;
}

// A file-safe label per run: --labels, else the file's stem made unique with -2, -3, ...
std::string unique_label(const ReportFlags& f, const std::vector<std::string>& labels,
                         std::size_t i, std::set<std::string>& used) {
  std::string label =
      file_safe_label(labels.empty() ? fs::path(f.files[i]).stem().string() : labels[i]);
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
  return label;
}

// Reads each telemetry file (and its summary), labels it and computes its metrics.
std::vector<Run> load_runs(const ReportFlags& f, const ReportOptions& o) {
  const std::vector<std::string>& files = f.files;
  std::vector<std::string> labels;
  if (f.labels) {
    labels = split(*f.labels, ',');
    if (labels.size() != files.size()) {
      throw UsageError("--labels: expected " + std::to_string(files.size()) +
                       " comma-separated labels (one per file), got " +
                       std::to_string(labels.size()));
    }
  }
  std::vector<std::string> summaries;
  if (f.summary) {
    summaries = split(*f.summary, ',');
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
    r.label = unique_label(f, labels, i, used);
    RunMetricsOptions mo = o.metrics;
    mo.timing_columns = r.tel.has_timing;
    mo.tracking_column = r.tel.has_tracking;
    r.m = compute_run_metrics(r.tel.rows, mo);
    if (i < summaries.size() && !summaries[i].empty()) r.summary = read_summary(summaries[i]);
  }
  return runs;
}

// All runs in one figure, then each --overlay NAME:LABEL,LABEL[;NAME:LABEL,...].
std::vector<Overlay> overlays_of(const std::optional<std::string>& spec,
                                 const std::vector<Run>& runs) {
  std::vector<Overlay> overlays{{"", {}}};
  for (std::size_t i = 0; i < runs.size(); ++i) overlays[0].runs.push_back(i);
  if (!spec) return overlays;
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
  return overlays;
}

// The data files and the script first, then the metrics (so that report.md and report.json
// exist even if gnuplot is missing). Returns report.json's text; figures gets the overlays'.
std::string write_report_files(std::vector<Run>& runs, const std::vector<Overlay>& overlays,
                               const ReportOptions& o, std::vector<std::string>& figures) {
  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec) throw UsageError("--out: cannot create " + o.out.string() + ": " + ec.message());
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
  for (const Overlay& ov : overlays) {
    figures.push_back(ov.name.empty() ? "contour.png" : "contour-" + ov.name + ".png");
    gp += overlay_script(runs, ov, o, figures.back());
  }
  write_text(o.out / "plots.gp", gp);

  Json list = Json::array();
  for (const Run& run : runs) list.push_back(run_json(run, o));
  std::string top = json_text(Json{{"settle_s", o.metrics.settle_s},
                                   {"u_limit_V", o.metrics.u_limit_V},
                                   {"runs", std::move(list)},
                                   {"overlays", figures},
                                   {"plots", o.plots}});
  write_text(o.out / "report.json", top + "\n");
  write_text(o.out / "report.md", markdown(runs, figures, o));
  return top;
}

void print_table(const std::vector<Run>& runs) {
  std::printf("%-24s %-20s %14s %14s %10s %8s\n", "run", "controller", "contour p-p [m]",
              "contour rms [m]", "max|u| [V]", "fault");
  for (const Run& r : runs) {
    std::printf("%-24s %-20s %14.6f %14.6f %10.3f %8s\n", r.label.c_str(), r.m.controller.c_str(),
                r.m.contour_pp_m, r.m.contour_rms_m,
                std::max(r.m.max_abs_u_V[0], r.m.max_abs_u_V[1]),
                r.m.fault == FaultCode::kNone ? "none" : "yes");
  }
}

int report_command(const ReportFlags& f) {
  const ReportOptions o = report_options(f);
  std::vector<Run> runs = load_runs(f, o);
  const std::vector<Overlay> overlays = overlays_of(f.overlay, runs);
  std::vector<std::string> figures;
  const std::string json = write_report_files(runs, overlays, o, figures);
  if (f.json) {
    std::cout << json << "\n";
  } else {
    print_table(runs);
  }
  if (!o.plots) {
    if (!f.json) std::printf("wrote %s/report.md, report.json (no plots)\n", o.out.c_str());
    return 0;
  }
  if (const std::optional<std::string> err = run_gnuplot(o.out)) {
    std::fprintf(stderr, "armctl report: %s\n", err->c_str());
    return 1;
  }
  std::size_t n = figures.size();
  for (const Run& r : runs) n += r.figures.size();
  if (!f.json) std::printf("wrote %s/report.md, report.json and %zu figures\n", o.out.c_str(), n);
  return 0;
}

}  // namespace

cli::Command add_report_command(CLI::App& parent) {
  auto f = std::make_shared<ReportFlags>();
  CLI::App* app = parent.add_subcommand(
      "report", "Figures (gnuplot), report.md and report.json from telemetry CSV files");
  app->add_option("files", f->files, "telemetry CSV files (up to 64)")
      ->required()
      ->expected(1, static_cast<int>(kMaxRuns))
      ->type_name("RUN.csv");
  cli::text(*app, "--out", f->out, "the report directory (created)", "DIR")->required();
  cli::number(*app, "--settle", f->settle_s, "time left out at the start (default 2 s)",
              cli::kSeconds, true);
  cli::number(*app, "--u-limit", f->u_limit_V, "the voltage limit drawn (default 10 V)",
              cli::kVolts);
  cli::number(*app, "--period", f->period_s,
              "the sampling period, when the telemetry was decimated (default: from t)",
              cli::kSeconds);
  cli::text(*app, "--labels", f->labels, "one label per file, comma-separated", "A,B,...");
  cli::text(*app, "--summary", f->summary, "the daemon's summary of each run, comma-separated",
            "S.json,...");
  cli::text(*app, "--overlay", f->overlay, "extra contour figures of chosen runs",
            "NAME:A,B[;NAME:...]");
  cli::text(*app, "--size", f->size, "figure size in pixels (default 960x640)", "WxH");
  cli::flag(*app, "--no-plots", f->no_plots, "no figures (report.md and report.json only)");
  cli::flag(*app, "--json", f->json, "print report.json");
  return {app, [f] {
            try {
              return report_command(*f);
            } catch (const AnalysisError& e) {
              throw UsageError(e.what());
            }
          }};
}

}  // namespace armctl
