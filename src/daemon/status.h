// The daemon's status reply (`armctl status`, the black box's .status.json, --summary): a
// function of what the supervisor read from the core, the loop, the telemetry writer and the
// process, so that its fields can be checked without running a loop.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "config/config.h"
#include "daemon/stream_server.h"
#include "runtime/control_core.h"
#include "runtime/cpu_sets.h"
#include "runtime/histogram.h"
#include "runtime/periodic_loop.h"
#include "runtime/rt_setup.h"
#include "runtime/telemetry_writer.h"
#include "runtime/tick_record.h"

namespace armctl {

struct StatusView {
  LoopState state = LoopState::kReady;
  FaultCode fault = FaultCode::kNone;
  StartRefusal start_refusal;  // the last start the loop refused (count 0: none)
  bool have_record = false;    // a tick has run: record is the latest one
  TickRecord record;
  std::uint64_t ticks_run = 0, overruns = 0, missed_periods = 0, telemetry_dropped = 0;
  double uptime_s = 0.0;  // since the daemon started [s]

  std::string telemetry_file, telemetry_error;
  std::uint64_t telemetry_rows = 0, telemetry_rotations = 0, telemetry_sink_dropped = 0;
  std::string blackbox_file;
  std::uint64_t blackboxes = 0;

  std::optional<std::uint64_t> loop_allocations;  // since the loop began; none: not counted
  std::optional<PageFaults> loop_page_faults;     // since the loop began; none: unreadable
  std::uint64_t heap_in_use_bytes = 0;            // the whole process's (mallinfo2) [bytes]
  CpuPlan cpus;
  CpuIntrusions loop_cpu_intrusions;  // read at start-up (cpu_sets.h)

  std::string hal;                         // the backend's name
  const Config* config = nullptr;          // in force; must be set
  std::string started_config_file;         // the file the daemon started with
  std::uint32_t config_version = 0;        // the core's
  std::uint64_t config_applied_tick = 0;   // the tick the version took effect
  TimingSummary wake_latency_us, exec_us;  // the loop's histograms [us]
  // The wake-up latency in TimingHistogram::kCoarseEdgesUs bins (a scope's histogram).
  std::array<std::uint64_t, TimingHistogram::kCoarseEdgesUs.size() + 1> wake_latency_bins{};
  double contour_pp_m = 0.0, contour_rms_m = 0.0;  // after settle_s (the writer's) [m]
  double contour_true_pp_m = 0.0;                  // of the true position (sim) [m]
  double track_max_m = 0.0, track_rms_m = 0.0;     // |y_d - y| after settle_s [m]
  double settle_s = 0.0;                           // contouring statistics skip this [s]
  StreamStats stream;                              // the live telemetry stream's subscribers
  std::uint64_t stream_feed_dropped = 0;           // records the stream's feed lost (all)
};

// The fields of v that the core, the loop and the telemetry writer hold, read now (the latest
// record first).
void read_loop_status(const ControlCore& core, const PeriodicLoop& loop,
                      const TelemetryWriter& writer, StatusView& v);

// {"ok": true, "state": ..., ...}: the fields in the order `armctl status` has always shown;
// "note" when no tick has run yet.
[[nodiscard]] std::string status_json(const StatusView& v);

// The controller's gains, {"Kp": [a, b], ...}, by the schema's names (config/schema.h).
[[nodiscard]] std::string gains_json(const ControllerConfig& c);

}  // namespace armctl
