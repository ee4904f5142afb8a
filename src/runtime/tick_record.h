// What one tick leaves behind: a fixed-size, trivially copyable record that the loop pushes into
// the telemetry ring and the status snapshot. Units in the names' suffixes or comments.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <type_traits>

namespace armctl {

enum class LoopState : std::uint8_t { kReady, kRunning, kStopping, kFault };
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
  Pair q{};                      // measured joint angles [rad]
  Pair y{};                      // h(q) [m]
  Pair yd{};                     // y_d(t) [m]
  Pair u{};                      // output written to the D/A [V]
  double ec_m = 0.0;             // contouring error of the measured y [m] (as the rig sees it)
  double ec_true_m = NAN;        // of the true y, where the backend knows it (sim) [m]
  double det_j = 0.0;            // det J(q) [m^2]
  Pair omega_d{};                // (17) [rad/s]
  Pair theta{};                  // (16) [rad/s]
  Pair xi{};                     // (58) [rad]
  Pair qd{};                     // (50) [rad]
  Pair qdot_est{};               // (56) [rad/s]
  float wake_latency_us = 0.0f;  // wake time minus deadline [us] (daemon only)
  float exec_us = 0.0f;          // wake to end of tick [us] (daemon only)
};
static_assert(std::is_trivially_copyable_v<TickRecord>);

}  // namespace armctl
