#include "daemon/run_text.h"

#include <cmath>
#include <cstdarg>
#include <cstdio>

namespace armctl {

namespace {

// printf into a string of any length.
[[gnu::format(printf, 1, 2)]] std::string format_text(const char* fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  va_list again;
  va_copy(again, ap);
  const int n = std::vsnprintf(nullptr, 0, fmt, ap);
  va_end(ap);
  std::string out(n > 0 ? static_cast<std::size_t>(n) : 0, '\0');
  if (n > 0) std::vsnprintf(out.data(), out.size() + 1, fmt, again);
  va_end(again);
  return out;
}

}  // namespace

LiveFigures live_figures(const TickRecord& r, const PeriodicLoop& loop,
                         const TelemetryWriter& writer) {
  LiveFigures f;
  f.state = r.state;
  f.tick = r.tick;
  f.t_s = r.t_s;
  f.ec_m = r.ec_m;
  f.etrack_m = r.etrack_m;
  f.latency_p99_us = loop.wake_latency().summary().p99_us;
  f.exec_p99_us = loop.exec_time().summary().p99_us;
  f.contour_pp_m = writer.contour_pp_m();
  f.overruns = loop.counters().overruns.load();
  f.telemetry_dropped = loop.counters().telemetry_dropped.load();
  return f;
}

ExitFigures exit_figures(const ControlCore& core, const PeriodicLoop& loop,
                         const TelemetryWriter& writer) {
  const LoopCounters& n = loop.counters();
  ExitFigures f;
  f.ticks = n.ticks.load();
  f.state = core.state();
  f.contour_pp_m = writer.contour_pp_m();
  f.contour_rms_m = writer.contour_rms_m();
  f.track_max_m = writer.track_max_m();
  f.track_rms_m = writer.track_rms_m();
  f.latency_us = loop.wake_latency().summary();
  f.exec_us = loop.exec_time().summary();
  f.overruns = n.overruns.load();
  f.missed_periods = n.missed_periods.load();
  f.telemetry_dropped = n.telemetry_dropped.load();
  f.rows_written = writer.rows_written();
  return f;
}

std::string live_line_text(const LiveFigures& f) {
  char pp_text[32];
  if (std::isnan(f.contour_pp_m)) {
    std::snprintf(pp_text, sizeof pp_text, "(settling) ");  // no sample after settle_s yet
  } else {
    std::snprintf(pp_text, sizeof pp_text, "%.6f m", f.contour_pp_m);
  }
  return format_text(
      "[%7.1f s] %-11s tick %8llu  t %6.2f s  ec %+9.6f m  p-p %s  track %8.6f m  "
      "latency p99 %4.0f us  exec p99 %3.0f us  overruns %llu  drops %llu\n",
      f.uptime_s, to_string(f.state), static_cast<unsigned long long>(f.tick), f.t_s, f.ec_m,
      pp_text, f.etrack_m, f.latency_p99_us, f.exec_p99_us,
      static_cast<unsigned long long>(f.overruns),
      static_cast<unsigned long long>(f.telemetry_dropped));
}

std::string exit_summary_text(const ExitFigures& f) {
  const TimingSummary& lat = f.latency_us;
  const TimingSummary& ex = f.exec_us;
  const std::string allocations =
      f.loop_allocations ? std::to_string(*f.loop_allocations) : "(not counted: sanitizer build)";
  return format_text(
      "armctld: stopped at 0 V after %.1f s, %llu ticks, state %s\n"
      "  contouring error after %.0f s: p-p %.6f m, rms %.6f m\n"
      "  tracking error |y_d - y|: max %.6f m, rms %.6f m\n"
      "  wake-up latency [us]: min %.1f  mean %.1f  p50 %.0f  p99 %.0f  p99.9 %.0f  max %.1f\n"
      "  execution time  [us]: min %.1f  mean %.1f  p50 %.0f  p99 %.0f  p99.9 %.0f  max %.1f\n"
      "  overruns %llu, missed periods %llu, telemetry dropped %llu, rows written %llu\n"
      "  loop thread: %s allocations, %ld minor / %ld major page faults while running\n",
      f.uptime_s, static_cast<unsigned long long>(f.ticks), to_string(f.state), f.settle_s,
      f.contour_pp_m, f.contour_rms_m, f.track_max_m, f.track_rms_m, lat.min_us, lat.mean_us,
      lat.p50_us, lat.p99_us, lat.p999_us, lat.max_us, ex.min_us, ex.mean_us, ex.p50_us, ex.p99_us,
      ex.p999_us, ex.max_us, static_cast<unsigned long long>(f.overruns),
      static_cast<unsigned long long>(f.missed_periods),
      static_cast<unsigned long long>(f.telemetry_dropped),
      static_cast<unsigned long long>(f.rows_written), allocations.c_str(),
      f.loop_page_faults.minor, f.loop_page_faults.major);
}

}  // namespace armctl
