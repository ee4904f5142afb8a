// The simulated plant's configuration section (plant:) and its mapping to the plant's
// parameters. Filled and validated by config/config.cpp.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "hal/sim/sim_plant.h"
#include "model/rig_params.h"

namespace armctl {

// A fault the sim backend injects (plant.faults), for testing the safety layer end to end.
// Never on the rig: the validator rejects plant.faults unless hal.backend is sim.
enum class InjectedFaultKind : std::uint8_t {
  kEncoderGlitch,     // one read: joint's count jumps by `counts` (trips the encoder-jump check)
  kEncoderFreeze,     // from at_s on, the joint's count stops changing (a stuck counter)
  kDacWriteFail,      // one write of a command fails (HalStatus::kWriteFailed)
  kCorruptParameter,  // the running controller's Kp'[joint] becomes NaN (corrupted memory)
  kExternalTorque,    // torque_V on joint for duration_s, after the D/A (a push, a collision)
  kPayload,           // from at_s on the plant's theta is `theta` (a mass picked up)
  kAmplifierLoss,     // from at_s on joint's amplifier delivers `gain` x the command
};
[[nodiscard]] const char* to_string(InjectedFaultKind k) noexcept;

struct InjectedFault {
  InjectedFaultKind kind = InjectedFaultKind::kEncoderGlitch;
  double at_s = 0.0;                // time after entering Running [s] (re-armed by every start)
  int joint = 0;                    // 0-based joint index (the file says joint: 1 | 2)
  std::int64_t counts = 0;          // encoder_glitch: the jump [counts], signed
  double torque_V = 0.0;            // external_torque: signed, the model's volt units (43)
  double duration_s = 0.0;          // external_torque: how long it acts [s]
  double gain = 1.0;                // amplifier_loss: the fraction of the command delivered, [0, 1]
  ThetaVector theta = kPaperTheta;  // payload: the plant's theta with the mass on
  bool operator==(const InjectedFault&) const = default;
};
inline constexpr std::size_t kMaxInjectedFaults = 8;

// plant.unmodeled: the rig's effects the model (43)-(48) lacks (hal/sim/unmodeled.h,
// docs/bench.md). Every one off at 0, the default.
struct UnmodeledConfig {
  Vec2 static_friction_V{0.0, 0.0};        // breakaway above theta_9..12 (47) [V]
  Vec2 stribeck_velocity_rad_s{0.0, 0.0};  // > 0 where static_friction_V > 0 [rad/s]
  Vec2 cogging_V{0.0, 0.0};                // ripple amplitude [V]
  Vec2 cogging_cycles_per_rev{0.0, 0.0};   // whole numbers >= 0 (the schema checks)
  Vec2 amplifier_bandwidth_hz{0.0, 0.0};   // 0: ideal [Hz]
  int dac_bits = 0;                        // 0: ideal
  int output_delay_ticks = 0;              // [loop periods]
};

struct PlantConfig {
  ThetaVector theta = kPaperTheta;  // the plant's theta (model mismatch if != model's)
  Vec2 q0_deg{45.0, 90.0};          // initial posture, also the encoders' preload posture
  int substeps = 10;                // RK4 steps per sample
  int counts_per_rev = 2000;        // 2000: s626 driver counts x1; 8000: x4; 0: exact
  Vec2 encoder_phase{0.5, 0.5};     // first-edge phase per joint, [0, 1)
  double noise_std_rad = 0.0;       // [rad]
  std::uint64_t noise_seed = 1;
  std::vector<InjectedFault> faults;  // at most kMaxInjectedFaults; sim backend only
  UnmodeledConfig unmodeled;
};

// The plant of the sim backend at sampling period period_s [s], with plant.faults
// (add_sim_faults) where configured.
[[nodiscard]] SimPlantParams sim_plant_params(const PlantConfig& plant, double period_s);

// plant.unmodeled as the plant's parameters.
[[nodiscard]] UnmodeledParams unmodeled_params(const UnmodeledConfig& c) noexcept;

// plant.faults into the plant's parameters, at_s rounded to whole periods: the SimHal injects
// them (corrupt_parameter through its FaultInjector, which the core applies to the
// controllers it owns). Set-up half: call before constructing the SimHal.
void add_sim_faults(const PlantConfig& plant, double period_s, SimPlantParams& p) noexcept;

}  // namespace armctl
