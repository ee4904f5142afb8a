#include "runtime/tick_record.h"

namespace armctl {

// The words status, the log, the stream and the report use for a state and a fault.
const char* to_string(LoopState s) noexcept {
  switch (s) {
    case LoopState::kReady:
      return "Ready";
    case LoopState::kRunning:
      return "Running";
    case LoopState::kStopping:
      return "Stopping";
    case LoopState::kFault:
      return "Fault";
    case LoopState::kApproaching:
      return "Approaching";
    case LoopState::kHolding:
      return "Holding";
    case LoopState::kReleasing:
      return "Releasing";
  }
  return "unknown";
}

const char* to_string(FaultCode f) noexcept {
  switch (f) {
    case FaultCode::kNone:
      return "none";
    case FaultCode::kHalRead:
      return "HAL read failed";
    case FaultCode::kHalWrite:
      return "HAL write failed";
    case FaultCode::kNonFinite:
      return "non-finite command";
    case FaultCode::kVoltageLimit:
      return "command beyond limits.u_max_V";
    case FaultCode::kJointLimit:
      return "joint limit";
    case FaultCode::kWorkspace:
      return "workspace limit";
    case FaultCode::kSingular:
      return "|det J| below limits.det_j_min_m2";
    case FaultCode::kEncoderJump:
      return "encoder jump beyond limits.max_joint_speed_rad_s";
    case FaultCode::kUnreachable:
      return "reference unreachable";
    case FaultCode::kOverrun:
      return "consecutive deadline overruns reached loop.overrun_limit";
    case FaultCode::kEncoderFrozen:
      return "encoder frozen: count unchanged beyond limits.encoder_frozen_s under |u| >= "
             "limits.encoder_frozen_u_V";
    case FaultCode::kStalled:
      return "loop stalled beyond loop.stall_limit_ms";
    case FaultCode::kFatalSignal:
      return "the process is dying (fatal signal or abort)";
  }
  return "unknown";
}

}  // namespace armctl
