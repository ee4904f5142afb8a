#include "hal/sim/sim_config.h"

#include <algorithm>
#include <cmath>

namespace armctl {

const char* to_string(InjectedFaultKind k) noexcept {
  switch (k) {
    case InjectedFaultKind::kEncoderGlitch:
      return "encoder_glitch";
    case InjectedFaultKind::kEncoderFreeze:
      return "encoder_freeze";
    case InjectedFaultKind::kDacWriteFail:
      return "dac_write_fail";
    case InjectedFaultKind::kCorruptParameter:
      return "corrupt_parameter";
    case InjectedFaultKind::kExternalTorque:
      return "external_torque";
    case InjectedFaultKind::kPayload:
      return "payload";
    case InjectedFaultKind::kAmplifierLoss:
      return "amplifier_loss";
  }
  return "unknown";
}

void add_sim_faults(const PlantConfig& plant, double period_s, SimPlantParams& p) noexcept {
  p.fault_count = 0;  // replaces any earlier list: calling it twice must not double a fault
  for (const InjectedFault& f : plant.faults) {
    if (p.fault_count == p.faults.size()) break;  // the validator allows no more
    SimFault s;
    switch (f.kind) {
      case InjectedFaultKind::kEncoderGlitch:
        s.kind = SimFaultKind::kEncoderGlitch;
        break;
      case InjectedFaultKind::kEncoderFreeze:
        s.kind = SimFaultKind::kEncoderFreeze;
        break;
      case InjectedFaultKind::kDacWriteFail:
        s.kind = SimFaultKind::kDacWriteFail;
        break;
      case InjectedFaultKind::kCorruptParameter:
        s.kind = SimFaultKind::kCorruptGain;  // applied by the core (FaultInjector)
        break;
      case InjectedFaultKind::kExternalTorque:
        s.kind = SimFaultKind::kExternalTorque;
        break;
      case InjectedFaultKind::kPayload:
        s.kind = SimFaultKind::kPayload;
        break;
      case InjectedFaultKind::kAmplifierLoss:
        s.kind = SimFaultKind::kAmplifierLoss;
        break;
    }
    s.at_periods = static_cast<std::uint64_t>(std::llround(f.at_s / period_s));
    s.joint = f.joint;
    s.counts = f.counts;
    s.torque_V = f.torque_V;
    // At least one period: a push shorter than T still acts on one sample's interval.
    s.duration_periods = std::max<std::uint64_t>(
        1, static_cast<std::uint64_t>(std::llround(f.duration_s / period_s)));
    s.gain = f.gain;
    s.theta = f.theta;
    p.faults[p.fault_count++] = s;
  }
}

UnmodeledParams unmodeled_params(const UnmodeledConfig& c) noexcept {
  UnmodeledParams p;
  p.static_friction_V = c.static_friction_V;
  p.stribeck_velocity_rad_s = c.stribeck_velocity_rad_s;
  p.cogging_V = c.cogging_V;
  for (int j = 0; j < 2; ++j)
    p.cogging_cycles_per_rev[static_cast<std::size_t>(j)] =
        static_cast<int>(std::lround(c.cogging_cycles_per_rev(j)));
  p.amplifier_bandwidth_hz = c.amplifier_bandwidth_hz;
  p.dac_bits = c.dac_bits;
  p.output_delay_ticks = c.output_delay_ticks;
  return p;
}

SimPlantParams sim_plant_params(const PlantConfig& plant, double period_s) {
  SimPlantParams p;
  p.theta = plant.theta;
  p.q0_rad = plant.q0_deg * (M_PI / 180.0);
  p.period_s = period_s;
  p.substeps = plant.substeps;
  p.counts_per_rev = plant.counts_per_rev;
  p.encoder_phase = plant.encoder_phase;
  p.noise_std_rad = plant.noise_std_rad;
  p.noise_seed = plant.noise_seed;
  p.u_limit_V = 10.0;
  p.unmodeled = unmodeled_params(plant.unmodeled);
  add_sim_faults(plant, period_s,
                 p);  // plant.faults act offline exactly as on the daemon's sim backend
  return p;
}

}  // namespace armctl
