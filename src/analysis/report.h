// The report's pieces (`armctl report`): runs read from telemetry with their metrics and the
// daemon's summary, the gnuplot data files and script for the paper's figures (Figs. 3-9),
// report.json and report.md. Errors about the input are AnalysisError; a file that cannot be
// written is armctl::Error (analysis/errors.h).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "analysis/errors.h"
#include "analysis/run_metrics.h"
#include "analysis/telemetry_read.h"
#include "base/json.h"

namespace armctl {

// What armctld --summary FILE says about the same run (its counters see every tick; the CSV
// only the rows that reached the file).
struct DaemonSummary {
  std::string path;
  std::optional<unsigned long long> overruns, missed_periods, telemetry_dropped, telemetry_rows,
      ticks_run;
  std::optional<TimingSummary> latency_us, exec_us;
  std::optional<double> contour_pp_m, contour_rms_m;
};

// Reads armctld --summary FILE (JSON); throws AnalysisError naming the file.
[[nodiscard]] DaemonSummary read_summary(const std::string& path);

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
  std::filesystem::path out;
  RunMetricsOptions metrics;
  int width = 960, height = 640;
  bool plots = true;
};

// printf into a std::string (at most 1023 characters).
[[nodiscard]] std::string strf(const char* f, ...) __attribute__((format(printf, 1, 2)));
// The colour of run i in the overlays and its own figures.
[[nodiscard]] const char* run_colour(std::size_t i);

// DIR/LABEL.dat: the Running rows, t y1 y2 yd1 yd2 e1 e2 u1 u2 ec (errors in mm).
void write_run_data(const std::filesystem::path& file, const Run& r);
// DIR/LABEL-timing.dat and DIR/LABEL-latency-hist.dat (runs with timing columns).
void write_timing_data(const std::filesystem::path& dir, const Run& r);
// The gnuplot commands of a run's own figures; adds their file names to r.figures.
[[nodiscard]] std::string per_run_script(Run& r, const ReportOptions& o, const std::string& colour);
// The gnuplot commands of one contour overlay of several runs, drawn into `figure`.
[[nodiscard]] std::string overlay_script(const std::vector<Run>& runs, const Overlay& ov,
                                         const ReportOptions& o, const std::string& figure);
// Runs gnuplot on DIR/plots.gp; what went wrong, if anything.
[[nodiscard]] std::optional<std::string> run_gnuplot(const std::filesystem::path& dir);

// A run's entry in report.json.
[[nodiscard]] Json run_json(const Run& r, const ReportOptions& o);
// report.md: the figures of merit of every run and the figures.
[[nodiscard]] std::string markdown(const std::vector<Run>& runs,
                                   const std::vector<std::string>& overlays,
                                   const ReportOptions& o);
void write_text(const std::filesystem::path& file, const std::string& text);

// "WxH" -> width, height in pixels (each 100..10000); false if malformed.
[[nodiscard]] bool parse_size(const std::string& text, int& width, int& height);
// A string safe as a file-name stem: [A-Za-z0-9._-], anything else becomes '-'.
[[nodiscard]] std::string file_safe_label(const std::string& text);

}  // namespace armctl
