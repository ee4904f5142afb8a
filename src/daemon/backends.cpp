#include "daemon/backends.h"

#include "hal/sim/sim_plant.h"
#include "runtime/control_core.h"
#include "runtime/offline_sim.h"
#ifdef ARMCTL_HAVE_COMEDI
#include "hal/comedi/comedi_hal.h"
#endif

namespace armctl {

std::unique_ptr<Hal> make_hal(const Config& cfg, HalUse use) {
  if (cfg.hal.backend == HalBackend::kSim) {
    // With plant.faults (the validator admits them on the sim backend only).
    return std::make_unique<SimHal>(sim_plant_params(cfg.plant, cfg.loop.period_s));
  }
#ifdef ARMCTL_HAVE_COMEDI
  return comedi::make_comedi_hal(cfg.hal.comedi, use == HalUse::kZeroOutputs
                                                     ? comedi::SetupMode::kOutputsOnly
                                                     : comedi::SetupMode::kFull);
#else
  (void)use;
  // Built without libcomedi (ARMCTL_WITH_COMEDI off or comedilib not found): say so instead of
  // pretending.
  throw HalError("hal.backend: comedi: this armctld was built without the Comedi backend");
#endif
}

FaultInjector* injected_faults(Hal& hal) noexcept { return dynamic_cast<SimHal*>(&hal); }

}  // namespace armctl
