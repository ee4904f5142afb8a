// What one tick leaves behind: a fixed-size, trivially copyable record that the loop pushes into
// the telemetry ring and the status snapshot. Units in the names' suffixes or comments.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <type_traits>

namespace armctl {

// Ready (0 V, amplifier off) -> Approaching -> Running -> Stopping -> Holding -> Releasing ->
// Ready, and Fault from any of them. Approaching: the minimum-jerk move onto the trajectory's
// start; Stopping: the controlled stop along the path; Holding: driven, at rest on a constant
// reference; Releasing: the output's ramp to 0 V (run.stop_ramp_s).
enum class LoopState : std::uint8_t {
  kReady,
  kRunning,
  kStopping,
  kFault,
  kApproaching,
  kHolding,
  kReleasing,
};
// Whether the loop drives the arm (the controller's output, or the release ramp, is written).
[[nodiscard]] constexpr bool driven(LoopState s) noexcept {
  return s != LoopState::kReady && s != LoopState::kFault;
}
[[nodiscard]] const char* to_string(LoopState s) noexcept;

enum class FaultCode : std::uint8_t {
  kNone,
  kHalRead,
  kHalWrite,
  kNonFinite,
  kVoltageLimit,
  kJointLimit,
  kWorkspace,
  kSingular,
  kEncoderJump,
  kUnreachable,
  kOverrun,
  kEncoderFrozen,  // a count unchanged too long under voltage (limits.encoder_frozen_*)
  kStalled,        // a wake-up later than loop.stall_limit_ms past its deadline
  kFatalSignal,    // the process is dying (a crash, an abort): runtime/last_resort.h
};
[[nodiscard]] const char* to_string(FaultCode f) noexcept;

using Pair = std::array<double, 2>;

struct TickRecord {
  std::uint64_t tick = 0;  // period index since the loop began
  double t_s = 0.0;        // time on the trajectory [s] (0 until Running)
  LoopState state = LoopState::kReady;
  FaultCode fault = FaultCode::kNone;
  bool config_applied = false;  // a reloaded configuration took effect at this tick
  std::uint32_t config_version = 0;
  Pair q{};                // measured joint angles [rad]
  Pair y{};                // h(q) [m]
  Pair yd{};               // y_d(t) [m]
  Pair u{};                // output written to the D/A [V]
  double ec_m = 0.0;       // contouring error of the measured y [m] (as the rig sees it)
  double etrack_m = 0.0;   // tracking error |y_d - y| [m] (0 while not driven)
  double ec_true_m = NAN;  // of the true y, where the backend knows it (sim) [m]
  double det_j = 0.0;      // det J(q) [m^2]
  Pair omega_d{};          // (17) [rad/s]
  Pair theta{};            // (16) [rad/s]
  Pair xi{};               // (58) [rad]
  Pair qd{};               // (50) [rad]
  Pair qdot_est{};         // (56) [rad/s]
  // In Ready only: a limit the posture breaks (joint, workspace, |det J|), reported and not
  // latched (nothing is driven); `start` is refused while it holds.
  FaultCode warning = FaultCode::kNone;
  float wake_latency_us = 0.0f;  // wake time minus deadline [us] (daemon only)
  float exec_us = 0.0f;          // wake to end of tick [us] (daemon only)
};
static_assert(std::is_trivially_copyable_v<TickRecord>);

}  // namespace armctl
