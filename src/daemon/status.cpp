#include "daemon/status.h"

#include "base/json.h"
#include "config/schema.h"
#include "runtime/timing_json.h"

namespace armctl {

namespace {

// {"minor": N, "major": N}, or null when the loop thread's counters cannot be read.
Json page_faults_json(const std::optional<PageFaults>& f) {
  if (!f) return nullptr;
  return Json{{"minor", f->minor}, {"major", f->major}};
}

Json gains_object(const ControllerConfig& c) {
  Json o = Json::object();
  const auto add = [&o](const char* key, const Vec2& g) { o[key] = json_pair(g(0), g(1)); };
  if (c.type == ControllerKind::kSyntheticVelocity) {
    for_each_gain(c.synthetic_velocity, add);
  } else {
    for_each_gain(c.inverse_dynamics, add);
  }
  return o;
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
  v.wake_latency_bins = loop.wake_latency().coarse();
  v.exec_us = loop.exec_time().summary();
  v.contour_pp_m = writer.contour_pp_m();
  v.contour_rms_m = writer.contour_rms_m();
  v.contour_true_pp_m = writer.contour_true_pp_m();
  v.track_max_m = writer.track_max_m();
  v.track_rms_m = writer.track_rms_m();
}

std::string gains_json(const ControllerConfig& c) { return json_text(gains_object(c)); }

namespace {

Json stream_json(const StatusView& v) {
  Json subscribers = Json::array();
  for (const SubscriberStats& s : v.stream.subscribers) {
    subscribers.push_back({{"pid", s.pid},
                           {"uid", s.uid},
                           {"rate_hz", s.rate_hz},
                           {"columns", s.columns},
                           {"frames_sent", s.frames_sent},
                           {"frames_dropped", s.frames_dropped}});
  }
  return Json{{"subscribers", subscribers},           {"subscriptions", v.stream.subscriptions},
              {"closed_slow", v.stream.closed_slow},  {"evicted", v.stream.evicted},
              {"frames_sent", v.stream.frames_sent},  {"frames_dropped", v.stream.frames_dropped},
              {"feed_dropped", v.stream_feed_dropped}};
}

// {"edges_us": [2, 5, ...], "counts": [n0, ..., n_last]}: counts[k] below edges_us[k] and at or
// above the edge before it; the last count at or beyond the last edge.
Json latency_bins_json(const StatusView& v) {
  Json edges = Json::array(), counts = Json::array();
  for (const std::size_t e : TimingHistogram::kCoarseEdgesUs) edges.push_back(e);
  for (const std::uint64_t n : v.wake_latency_bins) counts.push_back(n);
  return Json{{"edges_us", edges}, {"counts", counts}};
}

}  // namespace

std::string status_json(const StatusView& v) {
  const TickRecord& r = v.record;
  const Config& c = *v.config;
  Json o{
      {"ok", true},
      {"state", to_string(v.state)},
      {"fault", to_string(v.fault)},
      {"warning", r.warning == FaultCode::kNone ? std::string() : to_string(r.warning)},
      {"start_refusal", describe(v.start_refusal)},
      {"tick", v.have_record ? r.tick : 0},
      {"ticks_run", v.ticks_run},
      {"uptime_s", v.uptime_s},
      {"t_s", v.have_record ? r.t_s : 0.0},
      {"overruns", v.overruns},
      {"missed_periods", v.missed_periods},
      {"telemetry_dropped", v.telemetry_dropped},
      {"telemetry_rows", v.telemetry_rows},
      {"telemetry_file", v.telemetry_file},
      {"telemetry_error", v.telemetry_error},
      {"telemetry_rotations", v.telemetry_rotations},
      {"telemetry_sink_dropped", v.telemetry_sink_dropped},
      {"blackbox_file", v.blackbox_file},
      {"blackboxes", v.blackboxes},
      {"loop_allocations", v.loop_allocations ? Json(*v.loop_allocations) : Json(nullptr)},
      {"loop_page_faults", page_faults_json(v.loop_page_faults)},
      // Flat in steady state, so a soak sees a leak even inside the prefaulted, locked heap.
      {"heap_in_use_bytes", v.heap_in_use_bytes},
      {"loop_cpu", v.cpus.loop_cpu >= 0 ? Json(v.cpus.loop_cpu) : Json(nullptr)},
      {"housekeeping_cpus", cpu_list_text(v.cpus.housekeeping)},
      {"allowed_cpus", cpu_list_text(v.cpus.allowed)},
      {"loop_cpu_interrupts", v.loop_cpu_intrusions.interrupts},
      {"loop_cpu_unbound_workqueues", v.loop_cpu_intrusions.unbound_workqueues},
      {"loop_cpu_isolated", v.loop_cpu_intrusions.isolated},
      {"hal", v.hal},
      {"controller", to_string(c.controller.type)},
      {"trajectory", to_string(c.trajectory.kind)},
      {"trajectory_file", c.trajectory_source},
      {"approach", c.run.approach == ApproachMode::kSmooth ? "smooth" : "none"},
      {"gains", gains_object(c.controller)},
      {"u_max_V", json_pair(c.limits.u_max_V(0), c.limits.u_max_V(1))},
      {"config_file", c.source_path},
      {"started_config_file", v.started_config_file},
      {"config_hash", c.hash},
      {"config_version", v.config_version},
      {"config_applied_tick", v.config_applied_tick},
      {"wake_latency_us", timing_json(v.wake_latency_us)},
      {"wake_latency_histogram", latency_bins_json(v)},
      {"exec_us", timing_json(v.exec_us)},
      {"q", json_pair(r.q[0], r.q[1])},
      {"y", json_pair(r.y[0], r.y[1])},
      {"y_d", json_pair(r.yd[0], r.yd[1])},
      {"u", json_pair(r.u[0], r.u[1])},
      {"ec_m", r.ec_m},
      {"etrack_m", r.etrack_m},
      {"contour_pp_m", v.contour_pp_m},
      {"contour_rms_m", v.contour_rms_m},
      {"contour_true_pp_m", v.contour_true_pp_m},
      {"track_max_m", v.track_max_m},
      {"track_rms_m", v.track_rms_m},
      {"settle_s", v.settle_s},
      {"stream", stream_json(v)},
  };
  if (!v.have_record) o["note"] = "no tick has run yet";
  return json_text(o);
}

}  // namespace armctl
