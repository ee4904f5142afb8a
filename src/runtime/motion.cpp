#include "runtime/motion.h"

#include <algorithm>
#include <cmath>

namespace armctl {

void MotionSequencer::begin(std::uint64_t k, const MinJerkMove& approach, std::uint64_t n_approach,
                            double stop_s) noexcept {
  start_tick_ = k;
  default_stop_s_ = stop_s;
  approach_ = approach;
  n_approach_ = n_approach;
  phase_ = n_approach > 0 ? MotionPhase::kApproach : MotionPhase::kTrajectory;
}

void MotionSequencer::hold(const Vec2& y) noexcept {
  hold_y_ = y;
  phase_ = MotionPhase::kHold;
}

void MotionSequencer::stop(std::uint64_t k, double stop_s, double period_s) noexcept {
  if (phase_ != MotionPhase::kApproach && phase_ != MotionPhase::kTrajectory) return;
  stop_from_p_ = static_cast<double>(k - start_tick_) * period_s;
  stop_tick_ = k;
  stop_s_ = stop_s;
  phase_ = MotionPhase::kStop;
}

CartesianReference MotionSequencer::path(double p, const Trajectory& traj,
                                         double period_s) const noexcept {
  const double approach_s = static_cast<double>(n_approach_) * period_s;
  return p < approach_s ? approach_.at(p) : traj.at(p - approach_s);
}

MotionSample MotionSequencer::at(std::uint64_t k, const Trajectory& traj,
                                 double period_s) noexcept {
  MotionSample out;
  if (phase_ == MotionPhase::kApproach || phase_ == MotionPhase::kTrajectory) {
    const std::uint64_t since = k - start_tick_;
    if (since < n_approach_) {
      out.ref = approach_.at(static_cast<double>(since) * period_s);
      out.phase = MotionPhase::kApproach;
      return out;
    }
    phase_ = MotionPhase::kTrajectory;
    // Exactly (k - k_start - n_approach) T: with no approach, the paper's arithmetic.
    const double t = static_cast<double>(since - n_approach_) * period_s;
    if (t >= traj.duration_s()) {
      const CartesianReference end = traj.at(traj.duration_s());
      if (end.ydot.norm() < 1e-9 && end.yddot.norm() < 1e-9) {
        hold(end.y);
      } else {
        // A periodic run's end: slow down along the path as a stop does.
        stop(k, default_stop_s_, period_s);
      }
    } else {
      out.ref = traj.at(t);
      out.phase = MotionPhase::kTrajectory;
      out.trajectory_t_s = t;
      return out;
    }
  }
  if (phase_ == MotionPhase::kStop) {
    const double sigma = std::min(static_cast<double>(k - stop_tick_) * period_s / stop_s_, 1.0);
    const double s2 = sigma * sigma, s3 = s2 * sigma, s4 = s3 * sigma;
    const double rate = 1.0 - (10.0 * s3 - 15.0 * s4 + 6.0 * s4 * sigma);
    const double rate_dot = -(30.0 * s2 - 60.0 * s3 + 30.0 * s4) / stop_s_;  // [1/s]
    const double p = stop_from_p_ + stop_s_ * (sigma - 2.5 * s4 + 3.0 * s4 * sigma - s3 * s3);
    const CartesianReference on_path = path(p, traj, period_s);
    if (sigma >= 1.0) {
      hold(on_path.y);
    } else {
      out.ref.y = on_path.y;
      out.ref.ydot = on_path.ydot * rate;
      out.ref.yddot = on_path.yddot * (rate * rate) + on_path.ydot * rate_dot;
      out.phase = MotionPhase::kStop;
      const double approach_s = static_cast<double>(n_approach_) * period_s;
      out.trajectory_t_s = std::max(p - approach_s, 0.0);
      return out;
    }
  }
  if (phase_ == MotionPhase::kHold) {
    out.ref.y = hold_y_;
    out.phase = MotionPhase::kHold;
    return out;
  }
  return out;
}

}  // namespace armctl
