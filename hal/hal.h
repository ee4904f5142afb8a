// The hardware abstraction layer. Two halves (ros2_control's lesson):
//  - set-up: construct/open/configure; may allocate, block and throw (armctl::HalError);
//  - real-time: read() and write(), noexcept, no allocation, one batched I/O call each on the
//    rig, returning a status the loop acts on.
// The loop cannot tell the simulated plant from the rig: both sit behind this interface.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>

#include "hal/errors.h"

namespace armctl {

enum class HalStatus : std::uint8_t { kOk, kReadFailed, kWriteFailed, kDeviceLost };
[[nodiscard]] const char* to_string(HalStatus s) noexcept;

struct HalReading {
  Eigen::Vector2d q = Eigen::Vector2d::Zero();  // joint angles [rad]
  std::array<std::int64_t, 2> counts{};         // unwrapped encoder counts since the preload
  // The true joint state where a backend knows it (the simulator): for studies and for
  // telemetry of the true tracking error; never used for control unless a study asks.
  bool has_exact_qdot = false;
  Eigen::Vector2d exact_q = Eigen::Vector2d::Zero();     // [rad]
  Eigen::Vector2d exact_qdot = Eigen::Vector2d::Zero();  // [rad/s]
};

class Hal {
 public:
  virtual ~Hal() = default;
  Hal() = default;
  Hal(const Hal&) = delete;
  Hal& operator=(const Hal&) = delete;

  [[nodiscard]] virtual const char* name() const noexcept = 0;

  // Real-time half.
  // Called first in every tick with the index k of the period it woke in (k grows by more than
  // one when the loop skipped periods, or woke late: then the tick's own index is behind k).
  // Hardware ignores it; the simulator advances its plant to k T under the held output.
  virtual void on_tick(std::uint64_t /*k*/) noexcept {}
  [[nodiscard]] virtual HalStatus read(HalReading& out) noexcept = 0;
  [[nodiscard]] virtual HalStatus write(const Eigen::Vector2d& u_V) noexcept = 0;
  // The exact zero-volt code on every output (best effort: used on fault and stop).
  [[nodiscard]] virtual HalStatus write_zero() noexcept = 0;
  // Amplifier enable (no-op where there is none); driven high only while Running.
  [[nodiscard]] virtual HalStatus set_enable(bool /*on*/) noexcept { return HalStatus::kOk; }
  // Text of the last error, for the supervisor to log (never printed from the loop).
  [[nodiscard]] virtual const char* last_error() const noexcept { return ""; }
  // Position the counters were preloaded at [rad] (the arm's known start posture).
  [[nodiscard]] virtual Eigen::Vector2d reference_posture() const noexcept = 0;
};

}  // namespace armctl
