// Figures of merit of a run, accumulated tick by tick (no allocation): the contouring error
// e_C after the settle time (Section 4.5), the tracking error |y_d - y| over the same ticks, and
// the largest |u|. The settle time counts on the trajectory's clock, so a smooth approach is
// never in the figures.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "runtime/tick_record.h"

namespace armctl {

// The start of a run the figures leave out by default (its transient) [s]: simulate, compare,
// tune, report, identify validate and the daemon all count from here.
inline constexpr double kDefaultSettleS = 2.0;

class ContourStats {
 public:
  explicit ContourStats(double settle_s = kDefaultSettleS) noexcept : settle_s_(settle_s) {}
  void add(const TickRecord& r) noexcept {
    if (r.state != LoopState::kRunning || r.t_s < settle_s_) return;
    ec_min_ = std::min(ec_min_, r.ec_m);
    ec_max_ = std::max(ec_max_, r.ec_m);
    sum_sq_ += r.ec_m * r.ec_m;
    track_max_ = std::max(track_max_, r.etrack_m);
    track_sum_sq_ += r.etrack_m * r.etrack_m;
    if (!std::isnan(r.ec_true_m)) {
      true_min_ = std::min(true_min_, r.ec_true_m);
      true_max_ = std::max(true_max_, r.ec_true_m);
      ++n_true_;
    }
    u_max_ = std::max({u_max_, std::abs(r.u[0]), std::abs(r.u[1])});
    ++n_;
  }
  [[nodiscard]] std::uint64_t samples() const noexcept { return n_; }
  [[nodiscard]] double peak_to_peak_m() const noexcept { return n_ ? ec_max_ - ec_min_ : NAN; }
  [[nodiscard]] double rms_m() const noexcept {
    return n_ ? std::sqrt(sum_sq_ / static_cast<double>(n_)) : NAN;
  }
  // |y_d - y|: its largest value and rms. Not a peak-to-peak: it is never negative.
  [[nodiscard]] double track_max_m() const noexcept { return n_ ? track_max_ : NAN; }
  [[nodiscard]] double track_rms_m() const noexcept {
    return n_ ? std::sqrt(track_sum_sq_ / static_cast<double>(n_)) : NAN;
  }
  // The same of the true position (simulation only; NaN when the backend cannot know it).
  [[nodiscard]] double true_peak_to_peak_m() const noexcept {
    return n_true_ ? true_max_ - true_min_ : NAN;
  }
  [[nodiscard]] double max_abs_u_V() const noexcept { return n_ ? u_max_ : NAN; }
  [[nodiscard]] double settle_s() const noexcept { return settle_s_; }

 private:
  double settle_s_;
  double ec_min_ = std::numeric_limits<double>::infinity();
  double ec_max_ = -std::numeric_limits<double>::infinity();
  double sum_sq_ = 0.0;
  double track_max_ = 0.0;
  double track_sum_sq_ = 0.0;
  double u_max_ = 0.0;
  std::uint64_t n_ = 0;
  double true_min_ = std::numeric_limits<double>::infinity();
  double true_max_ = -std::numeric_limits<double>::infinity();
  std::uint64_t n_true_ = 0;
};

}  // namespace armctl
