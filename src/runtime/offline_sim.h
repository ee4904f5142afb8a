// The offline simulation: the daemon's ControlCore on the simulated plant under a virtual
// clock (tick k is time k T), as fast as the CPU allows.
#pragma once

#include <functional>
#include <optional>
#include <string>

#include "config/config.h"
#include "hal/sim/sim_plant.h"
#include "runtime/metrics.h"
#include "runtime/tick_record.h"

namespace armctl {

struct SimulationOptions {
  double duration_s = 10.0;
  double settle_s = kDefaultSettleS;
  std::string telemetry_path;   // empty: none
  bool exact_velocity = false;  // inverse dynamics with the plant's exact qdot (a study)
};

struct SimulationResult {
  ControllerKind controller = ControllerKind::kSyntheticVelocity;
  double duration_s = 0.0;
  double settle_s = 0.0;
  int counts_per_rev = 0;
  double contour_pp_m = 0.0;
  double contour_rms_m = 0.0;
  double contour_true_pp_m = 0.0;  // of the plant's true position (not seen by the rig)
  double track_max_m = 0.0;        // |y_d - y| after the settle time: largest, rms [m]
  double track_rms_m = 0.0;
  double max_abs_u_V = 0.0;
  std::uint64_t ticks = 0;
  FaultCode fault = FaultCode::kNone;
  double fault_t_s = 0.0;
  // Why the start was refused (nullopt if it was not): the run then never moved.
  std::optional<std::string> start_refusal;
};

// Throws TelemetryError if the telemetry file cannot be written. `observe`, if given, sees
// every tick's record (the faulting one too), for studies that need more than the result.
[[nodiscard]] SimulationResult run_offline(
    const Config& cfg, const SimulationOptions& opt,
    const std::function<void(const TickRecord&)>& observe = {});

}  // namespace armctl
