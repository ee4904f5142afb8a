#include "daemon/status.h"

#include "config/schema.h"
#include "protocol/json.h"

namespace armctl {

namespace {

// {"minor": N, "major": N}, or null when the loop thread's counters cannot be read.
std::string page_faults_json(const std::optional<PageFaults>& f) {
  if (!f) return "null";
  JsonObject o;
  o.add("minor", static_cast<long long>(f->minor)).add("major", static_cast<long long>(f->major));
  return o.str();
}

}  // namespace

void read_loop_status(const ControlCore& core, const PeriodicLoop& loop,
                      const TelemetryWriter& writer, StatusView& v) {
  v.have_record = loop.last_record(v.record);
  const LoopCounters& n = loop.counters();
  v.state = core.state();
  v.fault = core.fault();
  v.start_refusal = core.last_start_refusal();
  v.ticks_run = n.ticks.load();
  v.overruns = n.overruns.load();
  v.missed_periods = n.missed_periods.load();
  v.telemetry_dropped = n.telemetry_dropped.load();
  v.telemetry_rows = writer.rows_written();
  v.telemetry_error = writer.error();
  v.telemetry_rotations = writer.rotations();
  v.telemetry_sink_dropped = writer.sink_dropped();
  v.config_version = core.config_version();
  v.config_applied_tick = core.applied_tick();
  v.wake_latency_us = loop.wake_latency().summary();
  v.exec_us = loop.exec_time().summary();
  v.contour_pp_m = writer.contour_pp_m();
  v.contour_rms_m = writer.contour_rms_m();
  v.contour_true_pp_m = writer.contour_true_pp_m();
  v.track_max_m = writer.track_max_m();
  v.track_rms_m = writer.track_rms_m();
}

std::string gains_json(const ControllerConfig& c) {
  JsonObject o;
  const auto add = [&o](const char* key, const Vec2& g) { o.add_pair(key, g(0), g(1)); };
  if (c.type == ControllerKind::kSyntheticVelocity) {
    for_each_gain(c.synthetic_velocity, add);
  } else {
    for_each_gain(c.inverse_dynamics, add);
  }
  return o.str();
}

std::string status_json(const StatusView& v) {
  const TickRecord& r = v.record;
  const Config& c = *v.config;
  JsonObject o;
  o.add("ok", true)
      .add("state", to_string(v.state))
      .add("fault", to_string(v.fault))
      .add("warning", r.warning == FaultCode::kNone ? std::string() : to_string(r.warning))
      .add("start_refusal", describe(v.start_refusal))
      .add("tick", static_cast<unsigned long long>(v.have_record ? r.tick : 0))
      .add("ticks_run", static_cast<unsigned long long>(v.ticks_run))
      .add("uptime_s", v.uptime_s)
      .add("t_s", v.have_record ? r.t_s : 0.0)
      .add("overruns", static_cast<unsigned long long>(v.overruns))
      .add("missed_periods", static_cast<unsigned long long>(v.missed_periods))
      .add("telemetry_dropped", static_cast<unsigned long long>(v.telemetry_dropped))
      .add("telemetry_rows", static_cast<unsigned long long>(v.telemetry_rows))
      .add("telemetry_file", v.telemetry_file)
      .add("telemetry_error", v.telemetry_error)
      .add("telemetry_rotations", static_cast<unsigned long long>(v.telemetry_rotations))
      .add("telemetry_sink_dropped", static_cast<unsigned long long>(v.telemetry_sink_dropped))
      .add("blackbox_file", v.blackbox_file)
      .add("blackboxes", static_cast<unsigned long long>(v.blackboxes))
      .raw("loop_allocations", v.loop_allocations ? std::to_string(*v.loop_allocations) : "null")
      .raw("loop_page_faults", page_faults_json(v.loop_page_faults))
      // Flat in steady state, so a soak sees a leak even inside the prefaulted, locked heap.
      .add("heap_in_use_bytes", static_cast<unsigned long long>(v.heap_in_use_bytes))
      .raw("loop_cpu", v.cpus.loop_cpu >= 0 ? std::to_string(v.cpus.loop_cpu) : "null")
      .add("housekeeping_cpus", cpu_list_text(v.cpus.housekeeping))
      .add("allowed_cpus", cpu_list_text(v.cpus.allowed))
      .add("hal", v.hal)
      .add("controller", to_string(c.controller.type))
      .add("trajectory", to_string(c.trajectory.kind))
      .add("trajectory_file", c.trajectory_source)
      .add("approach", c.run.approach == ApproachMode::kSmooth ? "smooth" : "none")
      .raw("gains", gains_json(c.controller))
      .add("config_file", c.source_path)
      .add("started_config_file", v.started_config_file)
      .add("config_hash", c.hash)
      .add("config_version", v.config_version)
      .add("config_applied_tick", static_cast<unsigned long long>(v.config_applied_tick))
      .raw("wake_latency_us", timing_json(v.wake_latency_us))
      .raw("exec_us", timing_json(v.exec_us))
      .add_pair("q", r.q[0], r.q[1])
      .add_pair("y", r.y[0], r.y[1])
      .add_pair("y_d", r.yd[0], r.yd[1])
      .add_pair("u", r.u[0], r.u[1])
      .add("ec_m", r.ec_m)
      .add("etrack_m", r.etrack_m)
      .add("contour_pp_m", v.contour_pp_m)
      .add("contour_rms_m", v.contour_rms_m)
      .add("contour_true_pp_m", v.contour_true_pp_m)
      .add("track_max_m", v.track_max_m)
      .add("track_rms_m", v.track_rms_m)
      .add("settle_s", v.settle_s);
  if (!v.have_record) o.add("note", "no tick has run yet");
  return o.str();
}

}  // namespace armctl
