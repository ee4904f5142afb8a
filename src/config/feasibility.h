// Feasibility before motion: can the arm follow a reference at all? Sampled at the loop's
// period, each reference (a trajectory over its whole duration, or one period of an endless
// one; an approach) is mapped through the inverse kinematics (50)-(52), elbow branch
// q2 in [0, pi], and the model's inverse dynamics (55) without feedback, and checked against
// the limits: reach and limits.workspace, the |det J| floor, the joint limits, the joint speed
// and acceleration limits, and limits.feedforward_share of limits.u_max_V. A refusal names the
// time, the quantity, its value and the limit:
//   "trajectory: at t = 3.412 s joint 2 speed 14.2 rad/s exceeds limits.max_joint_speed_rad_s =
//    12 rad/s"
// ReferenceCheck::check is noexcept and allocation-free: the loop checks an approach with it at
// `start`, from the measured posture, before anything moves.
#pragma once

#include <cstdint>
#include <string>

#include "config/config.h"
#include "model/dynamics.h"
#include "model/kinematics.h"
#include "model/trajectory.h"

namespace armctl {

enum class Infeasibility : std::uint8_t {
  kNone,
  kReach,       // out of reach of the links: no inverse kinematics
  kWorkspace,   // |y| outside limits.workspace_r_min_m..workspace_r_max_m
  kSingular,    // |det J| below limits.det_j_min_m2
  kJointLimit,  // q outside limits.q_min_deg..q_max_deg
  kJointSpeed,  // |qdot| above limits.max_joint_speed_rad_s
  kJointAccel,  // |qddot| above limits.max_joint_accel_rad_s2
  kVoltage,     // the model's |u| above feedforward_share * u_max_V
};

struct Violation {
  Infeasibility what = Infeasibility::kNone;
  int joint = 0;       // 1 or 2 where the quantity is a joint's, else 0
  double t_s = 0.0;    // [s] from the reference's start
  double value = 0.0;  // in the quantity's unit (deg for joint angles)
  double limit = 0.0;
  int file_row = 0;  // the file kind's row at t_s, 0 otherwise
  // check_trajectory only: the same quantity's value farthest beyond the same limit, and when
  // (the first violation only grazes the limit; the worst says how far off the trajectory is).
  double worst_value = 0.0;
  double worst_t_s = 0.0;
  [[nodiscard]] explicit operator bool() const noexcept { return what != Infeasibility::kNone; }
};

class ReferenceCheck {
 public:
  explicit ReferenceCheck(const Config& c) noexcept;
  // The first limit the reference at t_s breaks, or none.
  [[nodiscard]] Violation check(double t_s, const CartesianReference& ref) const noexcept;

 private:
  const LimitsConfig& limits_;
  Kinematics kin_;
  Dynamics dyn_;
};

// The trajectory sampled at loop.period_s over its duration (one period if it is endless): the
// first violation, with the worst of its kind over the rest.
[[nodiscard]] Violation check_trajectory(const Config& c, const Trajectory& t);

// "at t = 3.412 s joint 2 speed 14.2 rad/s exceeds limits.max_joint_speed_rad_s = 12 rad/s
// (file row 17; worst 15.1 rad/s at t = 3.600 s)": the sentence after "<what>: ".
[[nodiscard]] std::string describe(const Violation& v);

}  // namespace armctl
