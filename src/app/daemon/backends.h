// Builds the HAL backend the configuration names (set-up half: may throw HalError).
#pragma once

#include <memory>

#include "config/config.h"
#include "hal/hal.h"

namespace armctl {

[[nodiscard]] std::unique_ptr<Hal> make_hal(const Config& cfg);

}  // namespace armctl
