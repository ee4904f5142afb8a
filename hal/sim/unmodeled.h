// Effects of a real direct-drive rig that the model (43)-(48) lacks, for the simulated plant
// (plant.unmodeled; docs/bench.md). Everything in the model's volt units, per joint:
//   - static friction above the Coulomb terms theta_9..12 (47), falling to them along a Stribeck
//     curve a_j exp(-(qdot_j / v_j)^2) sign(qdot_j), with Karnopp stick/slip at rest;
//   - cogging, a position-periodic torque c_j sin(n_j q_j) the drive must overcome;
//   - the amplifier's first-order lag from the D/A's volts to the torque;
//   - the D/A's quantisation to 2^bits steps over +-10 V;
//   - a transport delay of the output by whole loop periods.
// With the model's terms:  M(q) qddot + C qdot + Fv qdot + f_cl(qdot) + f_s(qdot) + c sin(n q)
//                          = tau,   tau' = 2 pi f (u_delayed - tau)
// Every effect is off at its zero; SimPlant runs its plain RK4 step unless one is on.
#pragma once

#include <array>
#include <cstddef>

#include "model/dynamics.h"

namespace armctl {

inline constexpr int kMaxOutputDelayTicks = 100;         // plant.unmodeled.output_delay_ticks
inline constexpr double kMaxAmplifierBandwidthHz = 1e4;  // plant.unmodeled.amplifier_bandwidth_hz
inline constexpr int kMinDacBits = 8;                    // plant.unmodeled.dac_bits, when not 0
inline constexpr int kMaxDacBits = 24;

struct UnmodeledParams {
  Vec2 static_friction_V = Vec2::Zero();            // a_j: breakaway above theta_9..12 [V]
  Vec2 stribeck_velocity_rad_s = Vec2::Zero();      // v_j: > 0 where a_j > 0 [rad/s]
  Vec2 cogging_V = Vec2::Zero();                    // c_j [V]
  std::array<int, 2> cogging_cycles_per_rev{0, 0};  // n_j
  Vec2 amplifier_bandwidth_hz = Vec2::Zero();       // f_j, 0: ideal [Hz]
  int dac_bits = 0;                                 // 0: ideal
  int output_delay_ticks = 0;                       // [loop periods]

  // True if any effect is on: SimPlant then takes the step below instead of its plain one.
  [[nodiscard]] bool any() const noexcept;
};

// The effects' state (the D/A's delay line, the amplifier's torque, which joints stick) and the
// integration of one sample with them. Sized at construction: nothing is allocated by step().
class UnmodeledPlant {
 public:
  explicit UnmodeledPlant(const UnmodeledParams& p) noexcept;

  // The D/A: u (already saturated to +-u_limit_V) quantised to its step, nearest.
  [[nodiscard]] Vec2 quantise(const Vec2& u_V, double u_limit_V) const noexcept;
  // Advances (q, qdot) by one sample of `substeps` RK4 steps of h [s] with the D/A holding u_V:
  // delayed, lagged, against cogging and stick/slip friction. What reaches the joints is
  // gain .* (the amplifiers' torque) + external_V (an injected amplifier loss and push).
  void step(const Dynamics& dyn, const Vec2& u_V, const Vec2& gain, const Vec2& external_V,
            double h, int substeps, Vec2& q, Vec2& qdot) noexcept;

  // Forgets which joints stick (the state was set from outside: SimPlant::set_state).
  void release() noexcept {
    stuck_ = {false, false};
    crossed_ = {false, false};
  }

  // The torque the amplifier delivers [V] and whether joint j sticks (for tests and telemetry).
  [[nodiscard]] const Vec2& torque() const noexcept { return tau_; }
  [[nodiscard]] bool stuck(int j) const noexcept { return stuck_[static_cast<std::size_t>(j)]; }
  // The static friction that would hold joint j at rest: theta_9..12 of (47) plus a_j [V].
  // direction: the sign of the torque that would move it.
  [[nodiscard]] double breakaway(const Dynamics& dyn, int j, double direction) const noexcept;
  // The Stribeck excess f_s(qdot) [V].
  [[nodiscard]] Vec2 stribeck(const Vec2& qdot) const noexcept;
  // The cogging torque at q + dq [V], dq within the substep whose start set_ripple_origin took.
  [[nodiscard]] Vec2 cogging(const Vec2& dq) const noexcept;
  // Forward dynamics with the effects, the joints in `held` locked (qddot_j = 0); drive_V is the
  // torque less cogging [V].
  [[nodiscard]] Vec2 acceleration(const Dynamics& dyn, const Vec2& q, const Vec2& qdot,
                                  const Vec2& drive_V,
                                  const std::array<bool, 2>& held) const noexcept;

 private:
  // Which joints stick for this substep (Karnopp): at rest (or crossing zero) and the torque
  // that would hold them within the breakaway level.
  // Zeroes the velocity of a joint that sticks.
  void decide_sticking(const Dynamics& dyn, const Vec2& q, Vec2& qdot) noexcept;
  // Would the joints in `held` stay at rest, with the others free? Their holding torques within
  // the breakaway levels.
  [[nodiscard]] bool holds(const Dynamics& dyn, const Vec2& q, const Vec2& qdot,
                           const std::array<bool, 2>& held) const noexcept;

  // c sin(n q) and c cos(n q) at the substep's start: the ripple at the RK4 stages and at the
  // next substep follows by the angle-sum formula (one sine and cosine a sample instead of
  // four sines a substep).
  void set_ripple_origin(const Vec2& q) noexcept;
  // The same after the joints turned by dq.
  void advance_ripple(const Vec2& dq) noexcept;

  // The torque at the joints for the amplifiers' torque tau [V].
  [[nodiscard]] Vec2 joint_torque(const Vec2& tau) const noexcept {
    return gain_.cwiseProduct(tau) + external_V_;
  }

  UnmodeledParams p_;
  Vec2 gain_ = Vec2::Ones();        // the amplifiers' share of their torque (this sample)
  Vec2 external_V_ = Vec2::Zero();  // a push on the joints (this sample) [V]
  Vec2 cycles_ = Vec2::Zero();      // n_j as doubles, 0 where cogging is off
  Vec2 ripple_sin_ = Vec2::Zero(), ripple_cos_ = Vec2::Zero();  // [V]
  std::array<Vec2, kMaxOutputDelayTicks + 1> delay_line_{};
  std::size_t head_ = 0;
  Vec2 tau_ = Vec2::Zero();
  std::array<bool, 2> stuck_{false, false};
  std::array<bool, 2> crossed_{false, false};  // qdot_j changed sign over the last substep
};

}  // namespace armctl
