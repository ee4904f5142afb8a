#include "hal/hal.h"

namespace armctl {

const char* to_string(HalStatus s) noexcept {
  switch (s) {
    case HalStatus::kOk:
      return "ok";
    case HalStatus::kReadFailed:
      return "read failed";
    case HalStatus::kWriteFailed:
      return "write failed";
    case HalStatus::kDeviceLost:
      return "device lost";
  }
  return "unknown";
}

}  // namespace armctl
