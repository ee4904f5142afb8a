#include "runtime/hold_window.h"

namespace armctl {

namespace {
// The reading moves in whole counts: an arm that came to rest inside the window and coasts on
// by a count is no push.
constexpr double kHysteresisCounts = 1.0;
}  // namespace

void HoldWindow::begin(const Vec2& q_hold, const Vec2& delta) noexcept {
  active_ = true;
  inside_ = false;
  resting_ = false;
  q_hold_ = q_hold;
  delta_ = delta;
}

bool HoldWindow::rest(std::uint64_t k, const Vec2& q, double window_counts,
                      std::uint64_t settle_ticks) noexcept {
  if (!active_ || window_counts <= 0.0 || (delta_.array() <= 0.0).any()) return false;
  const double err_counts = (q_hold_ - q).cwiseQuotient(delta_).cwiseAbs().maxCoeff();
  if (resting_ && err_counts > window_counts + kHysteresisCounts) {
    inside_ = false;
    resting_ = false;  // a push: full control from this tick on
    return false;
  }
  if (resting_) return true;
  if (err_counts > window_counts) {
    inside_ = false;
    return false;
  }
  if (!inside_) {
    inside_ = true;
    inside_since_ = k;
  }
  if (k - inside_since_ >= settle_ticks) resting_ = true;
  return resting_;
}

}  // namespace armctl
