// The daemon's loop in-process: a configuration's ControlCore on the sim backend, primed and
// started, under a PeriodicLoop at 1 kHz on a FakeClock, with its telemetry and event rings.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <utility>

#include "config/config.h"
#include "hal/sim/sim_plant.h"
#include "runtime/control_core.h"
#include "runtime/offline_sim.h"
#include "runtime/periodic_loop.h"
#include "runtime/spsc_ring.h"
#include "support/fake_clock.h"

namespace armctl::test {

struct SimLoop {
  SimLoop(std::shared_ptr<const Config> config, std::size_t telemetry_capacity,
          std::size_t event_capacity, std::int64_t stall_limit_ns = kDefaultStallLimitNs,
          const FakeClock& start_clock = FakeClock())
      : cfg(std::move(config)),
        hal(sim_plant_params(cfg->plant, cfg->loop.period_s)),
        core(*cfg, hal, &hal),
        clock(start_clock),
        telemetry(telemetry_capacity),
        events(event_capacity),
        loop(core, clock, 1'000'000, cfg->loop.overrun_limit, telemetry, events, stall_limit_ns) {
    core.prime();
    core.command(Command::kStart);
  }

  std::shared_ptr<const Config> cfg;
  SimHal hal;
  ControlCore core;
  FakeClock clock;
  SpscRing<TickRecord> telemetry;
  SpscRing<LoopEvent> events;
  PeriodicLoop loop;
};

}  // namespace armctl::test
