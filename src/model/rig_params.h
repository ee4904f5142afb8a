// The two-link direct-drive arm of Section 4: link lengths and the lumped parameters of Table 1.
#pragma once

#include <array>

namespace armctl {

// Table 1, already in volt units (the "bar" quantities are K^-1 times the physical ones, eq. 43),
// so a controller built on them outputs volts and the motor constants K are never needed.
//   theta[0..5]  = theta_1..theta_6  [kg m V/N]  inertia terms of M-bar (44)
//   theta[6..7]  = theta_7..theta_8  [V s/rad]   viscous friction Fv-bar (46)
//   theta[8..11] = theta_9..theta_12 [V]         asymmetric Coulomb friction f_cl (47)
using ThetaVector = std::array<double, 12>;

inline constexpr ThetaVector kPaperTheta = {0.0480, 0.0037, 0.0033, 0.0161, 0.0220, 0.0162,
                                            0.0070, 0.0071, 0.0571, 0.0067, 0.0554, 0.0105};

struct RigParams {
  double l1_m = 0.115;  // [m] experimental arm (Section 4.1), not the generic 0.15 m example
  double l2_m = 0.130;  // [m]
  ThetaVector theta = kPaperTheta;
};

}  // namespace armctl
