// Builds the HAL backend the configuration names (set-up half: may throw HalError).
#pragma once

#include <cstdint>
#include <memory>

#include "config/config.h"
#include "hal/hal.h"

namespace armctl {

// kZeroOutputs (armctld --zero-outputs): only what writing 0 V and dropping the enable needs;
// on the rig the encoder counters are left alone.
enum class HalUse : std::uint8_t { kControl, kZeroOutputs };

[[nodiscard]] std::unique_ptr<Hal> make_hal(const Config& cfg, HalUse use = HalUse::kControl);

}  // namespace armctl
