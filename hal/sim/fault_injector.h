// Faults the sim backend injects into what the core owns rather than into its own I/O
// (plant.faults corrupt_parameter). The core is given one at construction only when it runs on
// the sim backend (the daemon's backend factory, the offline simulation); the HAL interface
// carries no fault injection, and the rig's backends have none to give.
#pragma once

namespace armctl {

class FaultInjector {
 public:
  FaultInjector() = default;
  FaultInjector(const FaultInjector&) = delete;
  FaultInjector& operator=(const FaultInjector&) = delete;

  // Real-time (the tick asks once per controller step): true once, when the running
  // controller's gain Kp'[joint] is to become NaN (a corrupted memory).
  [[nodiscard]] virtual bool take_gain_corruption(int& joint) noexcept = 0;

 protected:
  // Never owned through this interface: the backend that implements it owns itself.
  ~FaultInjector() = default;
};

}  // namespace armctl
