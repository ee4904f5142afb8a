// What armctld prints for a person: the live line (--live, once a second) and the summary at
// exit. Functions of the figures, so that their text can be checked without a run.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "runtime/control_core.h"
#include "runtime/histogram.h"
#include "runtime/periodic_loop.h"
#include "runtime/rt_setup.h"
#include "runtime/telemetry_writer.h"
#include "runtime/tick_record.h"

namespace armctl {

struct LiveFigures {
  double uptime_s = 0.0;  // [s]
  LoopState state = LoopState::kReady;
  std::uint64_t tick = 0;
  double t_s = 0.0;             // [s]
  double ec_m = 0.0;            // contouring error (Section 4.5) [m]
  double etrack_m = 0.0;        // tracking error |y_d - y| [m]
  double contour_pp_m = 0.0;    // its peak-to-peak after settle_s; NaN: none yet [m]
  double latency_p99_us = 0.0;  // wake-up latency [us]
  double exec_p99_us = 0.0;     // execution time [us]
  std::uint64_t overruns = 0, telemetry_dropped = 0;
};

// The figures of record r (the latest), the loop's and the writer's now.
[[nodiscard]] LiveFigures live_figures(const TickRecord& r, const PeriodicLoop& loop,
                                       const TelemetryWriter& writer);

// "[   12.0 s] Running  tick    12000  t  12.00 s  ec ... drops 0\n".
[[nodiscard]] std::string live_line_text(const LiveFigures& f);

struct ExitFigures {
  double uptime_s = 0.0;  // [s]
  std::uint64_t ticks = 0;
  LoopState state = LoopState::kReady;
  double settle_s = 0.0;                           // [s]
  double contour_pp_m = 0.0, contour_rms_m = 0.0;  // after settle_s [m]
  double track_max_m = 0.0, track_rms_m = 0.0;     // |y_d - y| after settle_s [m]
  TimingSummary latency_us, exec_us;
  std::uint64_t overruns = 0, missed_periods = 0, telemetry_dropped = 0, rows_written = 0;
  std::optional<std::uint64_t> loop_allocations;  // none: not counted (a sanitizer build)
  PageFaults loop_page_faults;                    // while the loop ran
};

// The figures of the core, the loop and the writer now (uptime, settle time and the loop
// thread's counts are the caller's).
[[nodiscard]] ExitFigures exit_figures(const ControlCore& core, const PeriodicLoop& loop,
                                       const TelemetryWriter& writer);

// "armctld: stopped at 0 V after ... s, N ticks, state S\n" and five indented lines.
[[nodiscard]] std::string exit_summary_text(const ExitFigures& f);

}  // namespace armctl
