// Zero-phase low-pass filtering of a sampled signal, offline: a second-order Butterworth section
// (bilinear transform, cut-off pre-warped) run forwards and then backwards, so the result has no
// phase lag and the magnitude response |H|^2 (4th order, -6 dB at the cut-off). Both ends are
// extended by odd reflection and the filter starts in the steady state of its first input, so
// the ends' transients are small; the fit still leaves a margin at each end.
//
// One biquad is some twenty lines; a DSP library (liquid-dsp) would add a run-time dependency
// to the package for no more than this.
#pragma once

#include <vector>

namespace armctl {

struct Biquad {
  double b0 = 1.0, b1 = 0.0, b2 = 0.0, a1 = 0.0, a2 = 0.0;  // a0 = 1
};

// The Butterworth low-pass at cutoff_hz for sampling at sample_hz; requires
// 0 < cutoff_hz < sample_hz / 2 (throws std::invalid_argument otherwise).
[[nodiscard]] Biquad butterworth_lowpass(double cutoff_hz, double sample_hz);

// x filtered forwards and backwards with `f` (x.size() >= 2; shorter returns x).
[[nodiscard]] std::vector<double> filtfilt(const Biquad& f, const std::vector<double>& x);

// dx/dt by central differences (one-sided at the ends) at sampling interval dt_s.
[[nodiscard]] std::vector<double> derivative(const std::vector<double>& x, double dt_s);

}  // namespace armctl
