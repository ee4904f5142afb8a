// Whether a theta can be an arm at all: the conditions under which the model (43)-(47) is a
// mechanical system with forward dynamics at every posture. One check for every place a theta
// comes in (the configuration's model.theta and plant.theta, the fit's consistency, a theta
// fragment read back), so that they cannot disagree.
//
//   every parameter a positive finite number: theta_1..6 are mass moments, theta_7..8 viscous
//     and theta_9..12 Coulomb friction, all in volt units (rig_params.h);
//   M-bar (44) positive definite at every q2. M-bar = K^-1 M, K the positive diagonal of the
//     motor constants, M the symmetric inertia matrix; a 2x2 M is positive definite iff M_11 > 0
//     and det M > 0, i.e. iff M-bar_11 = theta_1 + 2 theta_2 cos q2 > 0 and
//       det M-bar = (theta_1 + 2 theta_2 cos q2) theta_6 - (theta_3 + theta_2 c)(theta_4 + theta_5
//       c)
//                 = (theta_1 theta_6 - theta_3 theta_4)
//                   + (2 theta_2 theta_6 - theta_3 theta_5 - theta_2 theta_4) c - theta_2 theta_5
//                   c^2
//     > 0 (c = cos q2). Both are decided in closed form over c in [-1, 1]: the linear one at
//     its ends, the quadratic one at its ends and, if it opens upwards, at its vertex.
//
// Over every q2, not only within limits.q_min_deg/q_max_deg: the simulated plant and the real
// arm are not bound by the software limits (a limit trips after the crossing, and the arm
// coasts on at 0 V), the limits reload live while theta does not, and a rigid arm's inertia
// matrix is positive definite at every posture anyway.
#pragma once

#include <string>
#include <vector>

#include "model/rig_params.h"

namespace armctl {

// What theta_k (index 0..11) stands for: "the viscous friction of joint 1".
[[nodiscard]] const char* theta_role(int index) noexcept;

// What keeps theta from being an arm, one sentence each naming the parameters (and, for M-bar,
// the q2 where it fails and by how much); empty if it can be one.
[[nodiscard]] std::vector<std::string> physical_theta_problems(const ThetaVector& theta);

}  // namespace armctl
