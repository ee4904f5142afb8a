// Figures of merit of one telemetry record (a run of `armctl simulate --telemetry` or of
// armctld), as `armctl report` prints them. The contouring error uses ContourStats itself, the
// class run_offline() and the daemon's telemetry writer use, so the numbers are the same
// definition (Running rows with t >= settle); they differ from `armctl simulate --json` only by
// the CSV's printing precision (ec: 9 significant digits, u: 6).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "runtime/histogram.h"
#include "runtime/metrics.h"
#include "runtime/tick_record.h"

namespace armctl {

struct RunMetricsOptions {
  double settle_s = kDefaultSettleS;  // contouring and Cartesian errors count from here [s]
  double u_limit_V = 10.0;            // |u_i| >= u_limit - 1e-9 counts as saturated [V]
  double period_s = 0.0;              // T [s]; 0: inferred from the rows (t against tick)
  bool timing_columns = false;        // the file has wake_latency_us and exec_us (a daemon run)
  bool tracking_column = true;        // the file has etrack; without it the tracking error is NaN
};

struct RunMetrics {
  std::size_t rows = 0;
  std::uint64_t first_tick = 0, last_tick = 0;
  double period_s = 0.0;         // T used [s]
  bool period_inferred = false;  // from the Running rows' t and tick (else given or default)
  std::uint64_t tick_step = 1;   // the most common tick increment between rows (decimation)
  std::string controller;        // inferred from the internals' columns, or "unknown"
  std::size_t running_rows = 0;
  double running_s = 0.0;  // last minus first t of the Running rows [s]
  LoopState final_state = LoopState::kReady;
  FaultCode fault = FaultCode::kNone;  // the first fault row's code
  double fault_t_s = 0.0;
  std::uint64_t fault_tick = 0;

  // Section 4.5, after the settle time (ContourStats).
  std::uint64_t contour_samples = 0;
  double contour_pp_m = 0.0, contour_rms_m = 0.0;
  double contour_true_pp_m = 0.0;    // of the plant's true position (sim only; NaN otherwise)
  double max_abs_u_settled_V = 0.0;  // ContourStats' max |u|: `armctl simulate --json`'s figure
  double track_max_m = 0.0, track_rms_m = 0.0;  // tracking error |y_d - y| (ContourStats) [m]
  // Cartesian errors y_d - y per axis, after the settle time [m].
  Pair err_max_abs_m{}, err_rms_m{}, err_pp_m{};
  // Voltages over every row (whole run, transient included).
  Pair max_abs_u_V{};
  std::array<std::uint64_t, 2> saturated_rows{};  // rows with |u_i| >= limit - 1e-9
  std::uint64_t saturated_rows_any = 0;
  Pair saturated_s{};  // rows x tick_step x T [s]
  double saturated_any_s = 0.0;

  // Daemon runs (wake_latency_us and exec_us columns).
  bool has_timing = false;
  TimingSummary latency_us, exec_us;  // same 1 us bins and percentile rule as the daemon
  std::uint64_t overrun_rows = 0;     // rows with wake latency + execution >= T: overruns
  double max_busy_us = 0.0;           // max of wake latency + execution [us]
  // Ticks absent from the CSV. Only meaningful when tick_step == 1 (no decimation).
  std::uint64_t missing_ticks = 0, gaps = 0;
  std::uint64_t missing_after_overrun = 0;  // gaps right after an overrun row: missed periods
  std::uint64_t missing_other = 0;          // other gaps: telemetry ring drops
};

[[nodiscard]] RunMetrics compute_run_metrics(const std::vector<TickRecord>& rows,
                                             const RunMetricsOptions& opt);

}  // namespace armctl
