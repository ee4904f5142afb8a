// The model (43)-(47) is linear in theta: M(q) qddot + C(q, qdot) qdot + Fv qdot + f_cl(qdot) =
// Y(q, qdot, qddot) theta, with Y a 2 x 12 regressor. The two rows share no parameter: joint 1's
// equation holds theta_1..3, theta_7, theta_9..10 only, joint 2's theta_4..6, theta_8,
// theta_11..12 (M-bar is not symmetric, docs/paper-notes.md item 4).
//
// For identification from quantised positions the inertial terms are written without the
// acceleration: Y = d/dt Ya(q, qdot) + Yb(q, qdot), exactly, with
//   row 1: Ya = [qdot1, cos q2 (2 qdot1 + qdot2), qdot2, 0...],  Yb = [0, 0, 0, ..., qdot1,
//   coulomb] row 2: Ya = [..., qdot1, cos q2 qdot1, qdot2, ...],  Yb = [..., sin q2 qdot1 (qdot1 +
//   qdot2),
//          ..., qdot2, coulomb]
// so that a filter F applied to both sides gives F u = (d/dt F Ya + F Yb) theta: the derivative
// falls on a filtered signal (docs/identification.md).
#pragma once

#include <Eigen/Core>
#include <array>

#include "model/kinematics.h"
#include "model/rig_params.h"

namespace armctl {

using RegressorRows = Eigen::Matrix<double, 2, 12>;

// The parameters each joint's equation holds (0-based indices into theta).
inline constexpr std::array<std::array<int, 6>, 2> kJointParameters{
    {{0, 1, 2, 6, 8, 9}, {3, 4, 5, 7, 10, 11}}};

// Y(q, qdot, qddot): Y theta = M qddot + C qdot + Fv qdot + f_cl(qdot)  [V].
[[nodiscard]] RegressorRows regressor(const Vec2& q, const Vec2& qdot, const Vec2& qddot) noexcept;

// The acceleration-free split of the same: Y = d/dt Ya + Yb along any motion.
void regressor_split(const Vec2& q, const Vec2& qdot, RegressorRows& ya,
                     RegressorRows& yb) noexcept;

// "theta_7" for index 6.
[[nodiscard]] const char* theta_name(int index) noexcept;

}  // namespace armctl
