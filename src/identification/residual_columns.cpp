#include "identification/residual_columns.h"

#include <cmath>

namespace armctl {

void append_residual_columns(const SegmentJoint& s, const Biquad& f, double dt, int harmonics,
                             ResidualColumns& out) {
  const auto fitted = static_cast<Eigen::Index>(s.fitted.size());
  const Eigen::Index old = out.fu_rate.size();
  const std::vector<double> rate = derivative(s.fu, dt);
  out.fu_rate.conservativeResize(old + fitted);
  out.ripple.conservativeResize(old + fitted, 2 * Eigen::Index{harmonics});
  for (Eigen::Index r = 0; r < fitted; ++r) {
    out.fu_rate(old + r) = rate[s.fitted[static_cast<std::size_t>(r)]];
  }
  const std::size_t n = s.qf.size();
  std::vector<double> sine(n, 0.0), cosine(n, 1.0), sin1(n), cos1(n);
  for (std::size_t k = 0; k < n; ++k) {
    sin1[k] = std::sin(s.qf[k]);
    cos1[k] = std::cos(s.qf[k]);
  }
  for (int h = 1; h <= harmonics; ++h) {
    // sin, cos of h q from those of (h - 1) q by the angle sum: no trigonometric call per line.
    for (std::size_t k = 0; k < n; ++k) {
      const double sh = sine[k] * cos1[k] + cosine[k] * sin1[k];
      cosine[k] = cosine[k] * cos1[k] - sine[k] * sin1[k];
      sine[k] = sh;
    }
    const std::vector<double> fs = filtfilt(f, sine);
    const std::vector<double> fc = filtfilt(f, cosine);
    for (Eigen::Index r = 0; r < fitted; ++r) {
      const std::size_t k = s.fitted[static_cast<std::size_t>(r)];
      out.ripple(old + r, 2 * (Eigen::Index{h} - 1)) = fs[k];
      out.ripple(old + r, 2 * (Eigen::Index{h} - 1) + 1) = fc[k];
    }
  }
  const auto slow = static_cast<Eigen::Index>(s.slow.size());
  const Eigen::Index old_slow = out.slow_fu.size();
  out.slow_phi.conservativeResize(old_slow + slow, 6);
  out.slow_fu.conservativeResize(old_slow + slow);
  for (Eigen::Index r = 0; r < slow; ++r) {
    const std::size_t k = s.slow[static_cast<std::size_t>(r)];
    for (int c = 0; c < 6; ++c) out.slow_phi(old_slow + r, c) = s.column[c][k];
    out.slow_fu(old_slow + r) = s.fu[k];
  }
}

}  // namespace armctl
