#include "identification/zero_phase.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace armctl {

Biquad butterworth_lowpass(double cutoff_hz, double sample_hz) {
  if (!(cutoff_hz > 0.0 && sample_hz > 0.0 && cutoff_hz < 0.5 * sample_hz)) {
    throw std::invalid_argument(
        "the filter's cut-off must lie between 0 and half the sampling rate");
  }
  const double k = std::tan(M_PI * cutoff_hz / sample_hz);  // pre-warped analogue cut-off
  const double k2 = k * k;
  const double norm = 1.0 / (1.0 + M_SQRT2 * k + k2);
  Biquad f;
  f.b0 = k2 * norm;
  f.b1 = 2.0 * f.b0;
  f.b2 = f.b0;
  f.a1 = 2.0 * (k2 - 1.0) * norm;
  f.a2 = (1.0 - M_SQRT2 * k + k2) * norm;
  return f;
}

namespace {

// One pass, transposed direct form II, its state set to the steady state of x[0] (unit DC
// gain: z1 = (1 - b0) x0, z2 = (b2 - a2) x0).
void run_pass(const Biquad& f, std::vector<double>& x) {
  double z1 = (1.0 - f.b0) * x.front(), z2 = (f.b2 - f.a2) * x.front();
  for (double& v : x) {
    const double in = v;
    const double out = f.b0 * in + z1;
    z1 = f.b1 * in - f.a1 * out + z2;
    z2 = f.b2 * in - f.a2 * out;
    v = out;
  }
}

// How many samples each end is extended by: about three time constants of the section.
std::size_t pad_length(const Biquad& f, std::size_t n) {
  // The poles' radius r gives the decay per sample; 3 / (1 - r) samples is e^-3 of a start.
  const double r = std::sqrt(std::max(0.0, f.a2));
  const double decay = r < 1.0 ? 3.0 / (1.0 - r) : static_cast<double>(n);
  return std::min(n - 1, static_cast<std::size_t>(std::ceil(decay)));
}

}  // namespace

std::vector<double> filtfilt(const Biquad& f, const std::vector<double>& x) {
  const std::size_t n = x.size();
  if (n < 2) return x;
  const std::size_t pad = pad_length(f, n);
  // Odd reflection about each end: 2 x[0] - x[pad..1], x, 2 x[n-1] - x[n-2..n-1-pad].
  std::vector<double> y;
  y.reserve(n + 2 * pad);
  for (std::size_t i = pad; i >= 1; --i) y.push_back(2.0 * x.front() - x[i]);
  y.insert(y.end(), x.begin(), x.end());
  for (std::size_t i = 1; i <= pad; ++i) y.push_back(2.0 * x.back() - x[n - 1 - i]);
  run_pass(f, y);
  std::reverse(y.begin(), y.end());
  run_pass(f, y);
  std::reverse(y.begin(), y.end());
  return {y.begin() + static_cast<std::ptrdiff_t>(pad),
          y.begin() + static_cast<std::ptrdiff_t>(pad + n)};
}

std::vector<double> derivative(const std::vector<double>& x, double dt_s) {
  const std::size_t n = x.size();
  std::vector<double> d(n, 0.0);
  if (n < 2) return d;
  d.front() = (x[1] - x[0]) / dt_s;
  d.back() = (x[n - 1] - x[n - 2]) / dt_s;
  for (std::size_t i = 1; i + 1 < n; ++i) d[i] = (x[i + 1] - x[i - 1]) / (2.0 * dt_s);
  return d;
}

}  // namespace armctl
