// The controllers' common real-time interface: plain input/output structs, one noexcept step.
// No I/O, clocks or allocation in step(); the loop owns time and hands it in.
#pragma once

#include <cstdint>

#include "model/kinematics.h"
#include "model/trajectory.h"

namespace armctl {

enum class ControllerKind : std::uint8_t { kSyntheticVelocity, kInverseDynamics };

[[nodiscard]] const char* to_string(ControllerKind kind) noexcept;
// Accepts "synthetic-velocity"/"synthetic_velocity" and "inverse-dynamics"/"inverse_dynamics".
[[nodiscard]] bool parse_controller_kind(const char* text, ControllerKind& kind) noexcept;

struct ControlInput {
  // The reference this tick: the trajectory's, the approach's, the stop's or the hold's (the
  // motion sequencer in the runtime decides; the controllers know no trajectory).
  CartesianReference ref;
  Vec2 q = Vec2::Zero();  // measured joint position [rad]
  // Exact joint velocity [rad/s], only for studies in simulation (the rig cannot measure it).
  // When set, the inverse-dynamics controller uses it instead of the Euler difference (56).
  bool has_exact_qdot = false;
  Vec2 exact_qdot = Vec2::Zero();
  // The hold's in-position window (runtime/hold_window.h): the feedback rests. u is the model's
  // torque for the reference's own motion alone, the integrators keep their value (frozen, not
  // reset) and the observers ((15)-(16), (56)) follow q, so that full control resumes bumplessly.
  bool in_position = false;
  // The reference is the hold's (Holding): the inverse-dynamics controller adds what (55)-(56)
  // lack to reach the window against Coulomb friction (control/inverse_dynamics.h).
  bool holding = false;
};

struct ControlOutput {
  Vec2 u = Vec2::Zero();   // command [V], before the safety layer's limits
  Vec2 y = Vec2::Zero();   // h(q) [m]
  Vec2 yd = Vec2::Zero();  // y_d(t) [m]
  double det_j = 0.0;      // det J(q) [m^2]
  // Synthetic-velocity internals (zero for inverse dynamics):
  Vec2 omega_d = Vec2::Zero();  // desired joint velocity (17) [rad/s]
  Vec2 theta = Vec2::Zero();    // synthetic velocity (16) [rad/s]
  Vec2 xi = Vec2::Zero();       // integrator state (58) [rad]
  // Inverse-dynamics internals (zero for synthetic velocity):
  Vec2 qd = Vec2::Zero();        // q_d (50) [rad]
  Vec2 qdot_est = Vec2::Zero();  // joint velocity used, (56) or exact [rad/s]
  bool ok = false;               // false: reference unreachable or a non-finite result
};

}  // namespace armctl
