// The reference over one run, tick by tick: an approach (a minimum-jerk move from where the
// tip stands onto the trajectory's start state), the trajectory, a controlled stop (the same
// path slowed to rest by time-scaling), and the hold at the point where it came to rest.
//
// Path time p runs through the approach (0 <= p < T_a) and on into the trajectory (its time is
// p - T_a). The approach lasts a whole number of ticks, so the trajectory's time is exactly
// (k - k_start - n_approach) T, the same arithmetic as with no approach (the paper's run).
//
// Controlled stop from tick k_s over T_s: with sigma = (k - k_s) T / T_s in [0, 1] and the rate
//   s(sigma) = 1 - (10 sigma^3 - 15 sigma^4 + 6 sigma^5)        (1 -> 0, s' = 0 at both ends)
// the path time advances as p = p_s + T_s (sigma - 5/2 sigma^4 + 3 sigma^5 - sigma^6), and
//   y_d = P(p),  ydot_d = P'(p) s,  yddot_d = P''(p) s^2 + P'(p) ds/dt.
// The tip decelerates along its own path, reaches rest with zero acceleration at sigma = 1
// (having covered T_s / 2 of path time), and holds there.
//
// No allocation, no exceptions: the loop calls every member.
#pragma once

#include <cstdint>

#include "model/min_jerk.h"
#include "model/trajectory.h"

namespace armctl {

enum class MotionPhase : std::uint8_t { kIdle, kApproach, kTrajectory, kStop, kHold };

struct MotionSample {
  CartesianReference ref;
  MotionPhase phase = MotionPhase::kIdle;
  double trajectory_t_s = 0.0;  // the trajectory's time [s] (0 in the approach)
};

class MotionSequencer {
 public:
  // A run from tick k: the approach (n_approach ticks of it; 0: none), then the trajectory;
  // stop_s [s]: the controlled stop that ends a periodic run's finite duration.
  void begin(std::uint64_t k, const MinJerkMove& approach, std::uint64_t n_approach,
             double stop_s) noexcept;
  // Holds y from now on (a constant reference).
  void hold(const Vec2& y) noexcept;
  // A controlled stop from tick k, over stop_s [s]; no-op unless approaching or on the
  // trajectory.
  void stop(std::uint64_t k, double stop_s, double period_s) noexcept;

  // The reference at tick k (k never goes back). A finite trajectory's end begins the
  // controlled stop by itself (a trajectory that ends at rest goes straight to the hold).
  [[nodiscard]] MotionSample at(std::uint64_t k, const Trajectory& traj, double period_s) noexcept;

  [[nodiscard]] MotionPhase phase() const noexcept { return phase_; }
  [[nodiscard]] const Vec2& hold_point() const noexcept { return hold_y_; }

 private:
  // The path at path time p: the approach, then the trajectory.
  [[nodiscard]] CartesianReference path(double p, const Trajectory& traj,
                                        double period_s) const noexcept;

  MotionPhase phase_ = MotionPhase::kIdle;
  std::uint64_t start_tick_ = 0;
  std::uint64_t n_approach_ = 0;
  MinJerkMove approach_;
  std::uint64_t stop_tick_ = 0;
  double stop_s_ = 0.0;
  double stop_from_p_ = 0.0;     // path time at the stop's start [s]
  double default_stop_s_ = 0.5;  // [s] for the end of a finite periodic run
  Vec2 hold_y_ = Vec2::Zero();
};

}  // namespace armctl
