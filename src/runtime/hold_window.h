// The hold's in-position window: a quiet Holding that keeps its stiffness against a push.
//
// Under full control a hold on quantised encoders limit-cycles: the reading is a whole number of
// counts off the hold point, so the synthetic-velocity integrator (58) winds until a count
// flips and then winds back, and the inverse-dynamics Euler difference (56) turns every flip
// into a velocity of one count per period; the counts flip hundreds of times a second and u
// buzzes at tenths of a volt while the tip stays within a count. Inside the window the feedback
// rests instead (ControlInput::in_position):
//   enter: every joint's measured error |q_hold - q| <= run.hold_window_counts counts, without
//          a break for run.hold_settle_s;
//   rest:  u is the model's torque for the resting reference (zero on this horizontal arm, g = 0
//          in (48)); the integrator is frozen, not reset; the observers (the filter (15)-(16),
//          the Euler difference (56)) keep following q, so that control resumes without a kick;
//   leave: in the first tick any joint's error exceeds the window by more than one count (a
//          push; one count of hysteresis, as an arm that came to rest may coast on by one),
//          full control again, with the integrator where it was.
// Both controllers must reach the window for it to help: the synthetic-velocity law does, as
// (57) compensates friction at omega_d (17), which carries the error; the inverse-dynamics hold
// evaluates friction at its approach velocity for the same reason (control/inverse_dynamics.h),
// as (55) at the Euler velocity, 0 at rest, stopped up to ~11 counts short against Coulomb
// friction. Entry does not wait for a still reading: a synthetic-velocity hold that has not yet
// rested keeps a count flipping, and only the window stops it.
// Errors are in counts of each joint's own encoder. With exact positions (no counts) there is
// no quantisation cycle to rest from, and no window.
#pragma once

#include <cstdint>

#include "model/kinematics.h"

namespace armctl {

class HoldWindow {
 public:
  // A hold of the joint angles q_hold [rad] begins; delta [rad/count] per joint (0: exact).
  void begin(const Vec2& q_hold, const Vec2& delta) noexcept;
  // The hold is over (a start, a release, a fault): the next hold begins afresh.
  void end() noexcept { active_ = false; }
  [[nodiscard]] bool active() const noexcept { return active_; }

  // Whether tick k rests, for the reading q [rad]; window [counts], settle [ticks].
  [[nodiscard]] bool rest(std::uint64_t k, const Vec2& q, double window_counts,
                          std::uint64_t settle_ticks) noexcept;

 private:
  bool active_ = false;
  bool inside_ = false;   // the error has been within the window since inside_since_
  bool resting_ = false;  // the feedback rests
  std::uint64_t inside_since_ = 0;
  Vec2 q_hold_ = Vec2::Zero();
  Vec2 delta_ = Vec2::Zero();
};

}  // namespace armctl
