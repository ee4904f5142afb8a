// The Comedi backend's configuration section (hal.comedi): channels, scaling, enable and
// heartbeat. Filled and validated by config/config.cpp; the backend reads nothing else.
#pragma once

#include <array>
#include <cstdint>
#include <string>

namespace armctl {

// hal.comedi.board: the s626 profile (its encoder preload, its D/A codes) or any Comedi board.
enum class ComediBoard : std::uint8_t { kS626, kGeneric };
[[nodiscard]] constexpr const char* to_string(ComediBoard b) noexcept {
  return b == ComediBoard::kS626 ? "s626" : "generic";
}

struct ComediChannel {
  int subdevice = 0;
  int channel = 0;
  int range = 0;
  double sign = 1.0;
  bool operator==(const ComediChannel&) const = default;
};

struct ComediConfig {
  std::string device = "/dev/comedi0";
  ComediBoard board = ComediBoard::kS626;
  std::array<ComediChannel, 2> encoders{};
  std::array<int, 2> encoder_counts_per_rev{2000, 2000};
  // Joint angle at the counters' preload count [deg] (encoders[i].q0_deg); when absent, the
  // paper's start posture plant.q0_deg: the arm is put there before the daemon starts.
  std::array<double, 2> encoder_q0_deg{45.0, 90.0};
  std::array<ComediChannel, 2> dacs{};
  // |output| clamp per D/A [V] (dacs[i].limit_V), applied after sign; 0: the range's full scale.
  std::array<double, 2> dac_limit_V{0.0, 0.0};
  bool has_enable = false;
  ComediChannel enable{};
  // A digital output toggled once per tick while the outputs are live (Running, Stopping) and
  // left still otherwise: an external retriggerable monostable or charge pump on it cuts the
  // amplifier enable when the toggling stops (a stop, a fault, a hung PC). docs/rig.md.
  bool has_heartbeat = false;
  ComediChannel heartbeat{};
  bool operator==(const ComediConfig&) const = default;
};

}  // namespace armctl
