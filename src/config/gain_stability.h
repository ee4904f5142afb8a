// Are a controller's gains stable at the loop's period, and is a live change of them a small
// step? Both judge the linearised error dynamics of the discrete-time loop (docs/paper-notes.md,
// "Gains the loop can run"):
//
// synthetic-velocity (57)-(58), filter (15)-(16), kinematic loop (17)-(18), at rest on a constant
// reference, linearised about a posture q (tanh e ~ e; Coriolis terms are second order; friction,
// which only damps, left out). With z = x + q, the filter's state measured from the arm:
//   omega_d = -G dq,  G = J(q)^-1 Ko J(q), taken as Ko_i I for each rate Ko_i    (17)
//   theta = omega_d + A z,  xidot = omega_d - theta = -A z                   (16), (58)
//   u = Kp' xidot + Ki' xi = -Kp' A z + Ki' xi                               (57)
//   the arm:  M(q) qddot = u, held over each period T (zero-order hold)
//   dq' = dq + T v + T^2/2 M^-1 u,   v' = v + T M^-1 u
//   z'  = z - T theta + (dq' - dq),  xi' = xi - T A z                        forward Euler (15)
// an 8-state linear map; the loop is stable if its spectral radius is below 1 at every elbow
// angle q2 where it may run (M depends on q2 alone): within the joint limits, the tip within
// limits.workspace_* and |det J| above limits.det_j_min_m2 (elsewhere the safety layer faults),
// sampled every 10 deg and at those bounds. G is similar to Ko, with its rates as eigenvalues;
// with Ko_1 != Ko_2 it is not normal, and towards a singular posture the linearisation grows a
// slow mode that sampling does not cause (it is there at T = 10 us, 0.24 1/s at q2 = 23 deg and
// Ko = (11, 6)): that is the |det J| floor's and the workspace's to keep away, not a bound on the
// gains at T, so each rate is judged as an isotropic loop.
//
// inverse-dynamics (55)-(56): with the model's M and terms cancelling the arm's, each joint's
// error e = q - q_d obeys qddot = a held over T, a = -Kp' e - Kv' (e - e_prev) / T (the Euler
// velocity (56)): a 3-state map per joint, stable if its spectral radius is below 1.
#pragma once

#include <optional>
#include <string>

#include "config/config.h"

namespace armctl {

// The largest spectral radius of the loop's linearised discrete error dynamics over the
// postures of the joint range (see above). Below 1: stable.
[[nodiscard]] double synthetic_velocity_spectral_radius(const RigParams& model,
                                                        const SyntheticVelocityGains& g,
                                                        const LimitsConfig& limits,
                                                        double period_s);
[[nodiscard]] double inverse_dynamics_spectral_radius(const InverseDynamicsGains& g,
                                                      double period_s);

// A refusal of c's gains (both controllers': the type may change at the next Ready reload) or
// "". It names the first gain that, changed from `baseline`'s to c's (in schema order, the
// ones before it already changed), makes the loop unstable, its value and the bound it must
// stay below with the others as they are:
//   key "controller.synthetic_velocity.Kp", what "joint 1: 50 V s/rad makes the loop unstable
//   at loop.period_s = 0.001 s (spectral radius 1.37 of its linearised error dynamics, docs/
//   paper-notes.md); with the other gains it must stay below 31.2 V s/rad"
struct GainRefusal {
  std::string key;   // "controller.synthetic_velocity.Kp"; "" when the gains are stable
  std::string what;  // the sentence after "<key>: "
  [[nodiscard]] explicit operator bool() const noexcept { return !key.empty(); }
};
[[nodiscard]] GainRefusal unstable_gains(const Config& c, const ControllerConfig& baseline);

// While the arm moves: the first gain of the running controller whose new value differs from
// the running one by more than running.limits.max_gain_step_factor (either way), as "<key>
// joint 1: 0.8 -> 8 V s/rad is a step of 10x, over limits.max_gain_step_factor = 4 ..." with
// what to do instead; nullopt if none does.
[[nodiscard]] std::optional<std::string> gain_step_refusal(const Config& running,
                                                           const Config& next);

}  // namespace armctl
