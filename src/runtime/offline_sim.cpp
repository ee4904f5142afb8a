#include "runtime/offline_sim.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <memory>
#include <stdexcept>

#include "runtime/control_core.h"
#include "runtime/errors.h"
#include "runtime/metrics.h"
#include "runtime/telemetry_csv.h"

namespace armctl {

SimulationResult run_offline(const Config& cfg, const SimulationOptions& opt,
                             const std::function<void(const TickRecord&)>& observe) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> csv(nullptr, &std::fclose);
  if (!opt.telemetry_path.empty()) {
    // Opened without blocking (a FIFO with no reader is refused at once, a non-telemetry file
    // is not overwritten); then written blocking: offline, a slow reader only slows the run.
    TelemetrySink sink = open_telemetry_sink(opt.telemetry_path);
    if (!sink.fd.valid()) throw TelemetryError(sink.error);
    (void)::fcntl(sink.fd.get(), F_SETFL, ::fcntl(sink.fd.get(), F_GETFL) & ~O_NONBLOCK);
    csv.reset(fdopen(sink.fd.get(), "w"));
    if (!csv) {
      throw TelemetryError(opt.telemetry_path +
                           ": cannot write telemetry: " + std::strerror(errno));
    }
    (void)sink.fd.release();  // csv closes it now
    write_csv_header(csv.get(), false);
  }
  SimHal hal(sim_plant_params(cfg.plant, cfg.loop.period_s));
  ControlCore core(cfg, hal, &hal);
  core.use_exact_velocity(opt.exact_velocity);
  core.prime();
  core.command(Command::kStart);
  ContourStats stats(opt.settle_s);
  SimulationResult res;
  res.controller = cfg.controller.type;
  res.duration_s = opt.duration_s;
  res.settle_s = opt.settle_s;
  res.counts_per_rev = cfg.plant.counts_per_rev;
  // Ticks 0..N: N = duration / T periods, so the last sample is at t = duration.
  const auto n = static_cast<std::uint64_t>(std::llround(opt.duration_s / cfg.loop.period_s));
  TickRecord rec;
  for (std::uint64_t k = 0; k <= n; ++k) {
    core.tick(k, rec);
    ++res.ticks;
    if (csv) write_csv_row(csv.get(), rec, false);
    if (observe) observe(rec);
    if (rec.state == LoopState::kFault) {
      res.fault = rec.fault;
      res.fault_t_s = static_cast<double>(k) * cfg.loop.period_s;
      break;
    }
    stats.add(rec);
  }
  // A full disk shows only here (the writes are buffered): a truncated file is an error.
  errno = 0;
  if (csv && (std::fflush(csv.get()) != 0 || std::ferror(csv.get()) != 0)) {
    throw TelemetryError(opt.telemetry_path +
                         ": telemetry write failed: " + std::strerror(errno != 0 ? errno : EIO));
  }
  if (const StartRefusal refusal = core.last_start_refusal(); refusal.count > 0) {
    res.start_refusal = describe(refusal);
  }
  res.contour_pp_m = stats.peak_to_peak_m();
  res.contour_rms_m = stats.rms_m();
  res.contour_true_pp_m = stats.true_peak_to_peak_m();
  res.track_max_m = stats.track_max_m();
  res.track_rms_m = stats.track_rms_m();
  res.max_abs_u_V = stats.max_abs_u_V();
  return res;
}

}  // namespace armctl
