#include "control/controller.h"

#include <cstring>

namespace armctl {

const char* to_string(ControllerKind kind) noexcept {
  switch (kind) {
    case ControllerKind::kSyntheticVelocity:
      return "synthetic-velocity";
    case ControllerKind::kInverseDynamics:
      return "inverse-dynamics";
  }
  return "unknown";
}

bool parse_controller_kind(const char* text, ControllerKind& kind) noexcept {
  if (std::strcmp(text, "synthetic-velocity") == 0 ||
      std::strcmp(text, "synthetic_velocity") == 0) {
    kind = ControllerKind::kSyntheticVelocity;
    return true;
  }
  if (std::strcmp(text, "inverse-dynamics") == 0 || std::strcmp(text, "inverse_dynamics") == 0) {
    kind = ControllerKind::kInverseDynamics;
    return true;
  }
  return false;
}

}  // namespace armctl
