#include "app/daemon/backends.h"

#include "hal/sim/sim_plant.h"
#include "runtime/offline_sim.h"

namespace armctl {

std::unique_ptr<Hal> make_hal(const Config& cfg) {
  if (cfg.hal.backend == "sim") return std::make_unique<SimHal>(sim_plant_params(cfg));
  // The Comedi backend (hal/comedi) is its own piece of work; until it is built into this
  // binary the daemon says so instead of pretending.
  throw HalError("hal.backend: comedi: this armctld was built without the Comedi backend");
}

}  // namespace armctl
