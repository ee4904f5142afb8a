#include "runtime/frozen_encoder.h"

#include <cmath>
#include <cstddef>

namespace armctl {

bool FrozenEncoderWatch::frozen(const Reading& r, const LimitsConfig& l, double period_s) noexcept {
  bool frozen = false;
  for (int j = 0; j < 2; ++j) {
    const auto i = static_cast<std::size_t>(j);
    // A quantised reading repeats exactly (the same count gives the same angle); an exact one
    // never does while the arm moves. The stretch starts at the last reading that differed.
    if (!r.have_prev || r.q(j) != r.prev_q(j)) {
      still_[i] = false;
      continue;
    }
    if (!still_[i]) {
      still_[i] = true;
      since_[i] = r.prev_k;
      ticks_[i] = 0;
      u_sum_[i] = 0.0;
    }
    ++ticks_[i];
    u_sum_[i] += r.held_u(j);
    const double still_s = static_cast<double>(r.k - since_[i]) * period_s;
    const double drive =
        std::abs(r.settling ? u_sum_[i] / static_cast<double>(ticks_[i]) : r.held_u(j));
    if (still_s > l.encoder_frozen_s && drive >= l.encoder_frozen_u_V) frozen = true;
  }
  return frozen;
}

}  // namespace armctl
