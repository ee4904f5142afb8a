// Builds the HAL backend the configuration names (set-up half: may throw HalError).
#pragma once

#include <cstdint>
#include <memory>

#include "config/config.h"
#include "hal/hal.h"
#include "hal/sim/fault_injector.h"

namespace armctl {

// kZeroOutputs (armctld --zero-outputs): only what writing 0 V and dropping the enable needs;
// on the rig the encoder counters are left alone.
enum class HalUse : std::uint8_t { kControl, kZeroOutputs };

[[nodiscard]] std::unique_ptr<Hal> make_hal(const Config& cfg, HalUse use = HalUse::kControl);

// The faults a backend injects into the core (plant.faults corrupt_parameter), for the core's
// construction: the sim backend's, null for the rig's.
[[nodiscard]] FaultInjector* injected_faults(Hal& hal) noexcept;

}  // namespace armctl
