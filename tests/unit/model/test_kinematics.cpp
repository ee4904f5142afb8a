// Kinematics (Section 4.1 with docs/paper-notes.md items 1-2), inverse kinematics (50), the joint
// reference (50)-(52) and the invertibility of M-bar (44). Every tolerance below is derived from
// the step and the machine epsilon, not guessed; the derivations are in the comments.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>

#include "model/dynamics.h"
#include "model/kinematics.h"
#include "model/rig_params.h"
#include "model/trajectory.h"
#include "support/test_support.h"

namespace armctl {
namespace {

using test::kEps;

const RigParams kRig{};

double wrap_angle(double a) { return std::remainder(a, 2.0 * M_PI); }

// --- J = dh/dq against central differences ---------------------------------------------------
//
// Each component of h is l1 sin(a) + l2 sin(b) (or cos), with a, b linear in q with coefficients
// 0 or 1. Any partial derivative of any order of a component is therefore bounded by
// L = l1 + l2, and so is |h_i| itself.
//
// Central difference: (f(x + s) - f(x - s)) / (2 s) = f'(x) + s^2/6 f'''(xi), so the truncation
// error is at most s^2/6 L.
// Rounding: each evaluation of h_i is a few correctly rounded operations on numbers bounded by L,
// error <= 2 eps L; the difference of two is <= 4 eps L, divided by 2 s: 2 eps L / s. The
// arguments x +- s are rounded too (|x| <= pi + 1): an error of eps (pi + 1) / 2 in each shifts
// f by at most L eps (pi + 1) / 2 each, another (pi + 1) eps L / (2 s) after the division.
// In total rounding <= (2 + (pi + 1) / 2) eps L / s < 4.1 eps L / s.
// The sum L (s^2/6 + 4.1 eps / s) is minimal at s = (12.3 eps)^(1/3) ~ 1.4e-5.
TEST(Kinematics, JacobianMatchesCentralDifferencesOfH) {
  const Kinematics kin(kRig);
  const double L = kin.l1() + kin.l2();
  const double s = std::cbrt(12.3 * kEps);
  const double tol = L * (s * s / 6.0 + 4.1 * kEps / s);
  double worst = 0.0;
  constexpr int kN = 25;
  for (int i = 0; i < kN; ++i) {
    for (int j = 0; j < kN; ++j) {
      const Vec2 q(-M_PI + 2.0 * M_PI * i / (kN - 1), -M_PI + 2.0 * M_PI * j / (kN - 1));
      const Mat2 jac = kin.jacobian(q);
      for (int c = 0; c < 2; ++c) {
        const Vec2 dq = s * Vec2::Unit(c);
        const Vec2 fd = (kin.forward(q + dq) - kin.forward(q - dq)) / (2.0 * s);
        const double err = (fd - jac.col(c)).cwiseAbs().maxCoeff();
        worst = std::max(worst, err);
        ASSERT_LE(err, tol) << "q = " << q.transpose() << ", column " << c;
      }
    }
  }
  // The text's typo J(2,1) = l2 sin q1 + ... would differ by (l2 - l1) |sin q1|, up to 0.015 m.
  EXPECT_LT(worst, 1e-6 * (kin.l2() - kin.l1()));
  RecordProperty("worst_abs_error", std::to_string(worst));
  RecordProperty("tolerance", std::to_string(tol));
}

// --- Jdot(q, v) against central differences of J along v -------------------------------------
//
// g(s) = J(q + s v) has g'(0) = Jdot(q, v). Each entry of J is l1 cos(a) + l2 cos(b) (or sin) with
// a = q1, b = q1 + q2, so its third derivative along v is bounded by
// l1 |v1|^3 + l2 |v1 + v2|^3 <= L |v|_1^3. Truncation: s^2/6 L |v|_1^3.
// Rounding: entries are bounded by L, evaluation error <= 2 eps L each, 2 eps L / s after the
// difference and division; the rounded arguments q + s v (|q_i| <= pi + 1) move each entry by at
// most L |dq|_1 <= 2 L eps (pi + 1) / 2 = L eps (pi + 1), i.e. (pi + 1) eps L / s after the
// division. Rounding <= (2 + pi + 1) eps L / s < 6.2 eps L / s.
// L (|v|_1^3 s^2 / 6 + 6.2 eps / s) is minimal at s = (18.6 eps / |v|_1^3)^(1/3).
TEST(Kinematics, JacobianDotMatchesCentralDifferencesOfJAlongV) {
  const Kinematics kin(kRig);
  const double L = kin.l1() + kin.l2();
  const Vec2 velocities[] = {{1.0, 0.0}, {0.0, 1.0}, {3.0, -4.0}, {-2.5, 0.7}, {4.0, 4.0}};
  constexpr int kN = 13;
  for (const Vec2& v : velocities) {
    const double v1 = v.lpNorm<1>();
    const double s = std::cbrt(18.6 * kEps / (v1 * v1 * v1));
    const double tol = L * (v1 * v1 * v1 * s * s / 6.0 + 6.2 * kEps / s);
    for (int i = 0; i < kN; ++i) {
      for (int j = 0; j < kN; ++j) {
        const Vec2 q(-M_PI + 2.0 * M_PI * i / (kN - 1), -M_PI + 2.0 * M_PI * j / (kN - 1));
        const Mat2 fd = (kin.jacobian(q + s * v) - kin.jacobian(q - s * v)) / (2.0 * s);
        const double err = (fd - kin.jacobian_dot(q, v)).cwiseAbs().maxCoeff();
        ASSERT_LE(err, tol) << "q = " << q.transpose() << ", v = " << v.transpose();
      }
    }
  }
}

TEST(Kinematics, DeterminantIsL1L2SinQ2) {
  const Kinematics kin(kRig);
  for (double q1 : {-2.0, 0.3, 1.9}) {
    for (double q2 : {-2.5, -0.4, 0.0, 0.8, M_PI / 2.0, 3.0}) {
      const Vec2 q(q1, q2);
      // det of a 2x2 with entries <= L: rounding <= 4 eps L^2.
      const double L = kin.l1() + kin.l2();
      EXPECT_NEAR(kin.jacobian_det(q), kin.jacobian(q).determinant(), 4.0 * kEps * L * L);
      EXPECT_NEAR(kin.jacobian_det(q), kin.l1() * kin.l2() * std::sin(q2), 4.0 * kEps * L * L);
    }
  }
}

TEST(Kinematics, StartPostureMatchesHeaderComment) {
  // q(0) = [45, 90] deg: y = (l1 sin 45 + l2 sin 135, -l1 cos 45 - l2 cos 135)
  //                        = ((l1 + l2) / sqrt 2, (l2 - l1) / sqrt 2).
  const Kinematics kin(kRig);
  const Vec2 y = kin.forward(Vec2(M_PI / 4.0, M_PI / 2.0));
  EXPECT_NEAR(y(0), (kRig.l1_m + kRig.l2_m) / std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(y(1), (kRig.l2_m - kRig.l1_m) / std::sqrt(2.0), 1e-15);
}

// --- Inverse kinematics (50) -------------------------------------------------------------------
//
// IK error bound. Treat the forward evaluation y = h(q) and the IK's own arithmetic as a
// backward error of at most c eps L in y (c = 16: a handful of rounded operations on numbers
// bounded by L, with acos/atan2 faithfully rounded). The forward error in q is then at most
// ||J^-1||_2 c eps L, and ||J^-1||_2 = sigma_max / |det J| <= ||J||_F / |det J|
// = sqrt(|y|^2 + l2^2) / (l1 l2 |sin q2|) <= sqrt(L^2 + l2^2) / (l1 l2 |sin q2|).
double ik_tolerance(const Kinematics& kin, double q2) {
  const double L = kin.l1() + kin.l2();
  const double cond =
      std::sqrt(L * L + kin.l2() * kin.l2()) / (kin.l1() * kin.l2() * std::abs(std::sin(q2)));
  return cond * 16.0 * kEps * L;
}

TEST(InverseKinematics, RoundTripOverTheWorkspace) {
  const Kinematics kin(kRig);
  constexpr int kN1 = 36, kN2 = 40;
  double worst_ratio = 0.0;
  for (int i = 0; i < kN1; ++i) {
    for (int j = 0; j < kN2; ++j) {
      // q2 strictly inside (0, pi): the elbow branch (50) returns.
      const Vec2 q(-M_PI + 2.0 * M_PI * i / kN1, M_PI * (j + 0.5) / kN2);
      Vec2 back(NAN, NAN);
      ASSERT_TRUE(kin.inverse(kin.forward(q), back)) << "q = " << q.transpose();
      const double tol = ik_tolerance(kin, q(1));
      const double e1 = std::abs(wrap_angle(back(0) - q(0)));
      const double e2 = std::abs(back(1) - q(1));
      ASSERT_LE(e1, tol) << "q = " << q.transpose();
      ASSERT_LE(e2, tol) << "q = " << q.transpose();
      worst_ratio = std::max({worst_ratio, e1 / tol, e2 / tol});
    }
  }
  RecordProperty("worst_error_over_tolerance", std::to_string(worst_ratio));
}

TEST(InverseKinematics, ForwardOfInverseReproducesThePoint) {
  // The other direction, on points of the plane: h(IK(y)) = y to the backward error c eps L.
  const Kinematics kin(kRig);
  const double L = kin.l1() + kin.l2();
  for (int i = 0; i < 24; ++i) {
    for (double r : {kin.reach_min() * 1.01, 0.05, 0.1061 * std::sqrt(2.0), 0.2, L * 0.999}) {
      const double phi = 2.0 * M_PI * i / 24.0;
      const Vec2 y = r * Vec2(std::cos(phi), std::sin(phi));
      Vec2 q;
      ASSERT_TRUE(kin.inverse(y, q));
      EXPECT_GE(q(1), 0.0);
      EXPECT_LE(q(1), M_PI);
      EXPECT_LE((kin.forward(q) - y).norm(), 16.0 * kEps * L) << "y = " << y.transpose();
    }
  }
}

TEST(InverseKinematics, RejectsUnreachablePointsAndLeavesQUntouched) {
  const Kinematics kin(kRig);
  const Vec2 sentinel(123.0, -456.0);
  for (int i = 0; i < 8; ++i) {
    const double phi = 2.0 * M_PI * i / 8.0;
    const Vec2 dir(std::cos(phi), std::sin(phi));
    for (double r : {kin.reach_max() * 1.001, kin.reach_max() + 1e-6, 1.0, kin.reach_min() * 0.999,
                     kin.reach_min() * 0.5, 0.0}) {
      Vec2 q = sentinel;
      EXPECT_FALSE(kin.inverse(r * dir, q)) << "r = " << r;
      EXPECT_EQ(q, sentinel);
    }
  }
  for (const Vec2& bad : {Vec2(NAN, 0.1), Vec2(0.1, NAN), Vec2(INFINITY, 0.0)}) {
    Vec2 q = sentinel;
    EXPECT_FALSE(kin.inverse(bad, q));
    EXPECT_EQ(q, sentinel);
  }
  // Just inside the reach is accepted.
  Vec2 q = sentinel;
  EXPECT_TRUE(kin.inverse(Vec2(0.0, kin.reach_max() * (1.0 - 1e-9)), q));
  EXPECT_TRUE(kin.inverse(Vec2(kin.reach_min() * (1.0 + 1e-9), 0.0), q));
}

// --- Joint reference (50)-(52) along the circle (49) --------------------------------------------
//
// q(t) = IK(y_d(t)) is smooth along the paper's circle (it stays away from the singular postures).
// Central differences of q:
//   qdot:  (q(t+s) - q(t-s)) / (2 s),         truncation s^2/6 Q3,  rounding dq / s,
//   qddot: (q(t+s) - 2 q(t) + q(t-s)) / s^2,  truncation s^2/12 Q4, rounding 4 dq / s^2,
// with dq the IK error bound above (at the circle's smallest sin q2) and Q3, Q4 bounds on
// |q'''|, |q''''|. These are estimated from coarse (H = 5 ms) five-point differences of the IK
// itself over the whole circle, doubled to cover the estimate's own O(H^2) error. Steps: the
// minimisers s = (3 dq / Q3)^(1/3) and s = (24 dq / Q4)^(1/4).
class JointReferenceAlongCircle : public ::testing::Test {
 protected:
  Kinematics kin_{kRig};
  CircleTrajectory circle_{CircleParams{}};
  double period_ = 2.0 * M_PI * CircleParams{}.radius_m / CircleParams{}.speed_mps;  // [s]

  Vec2 q_at(double t) const {
    Vec2 q;
    EXPECT_TRUE(kin_.inverse(circle_.at(t).y, q));
    return q;
  }
};

TEST_F(JointReferenceAlongCircle, VelocityAndAccelerationMatchDifferencesOfIK) {
  constexpr int kSamples = 256;
  // Bounds on the higher derivatives and on sin q2 along the circle.
  const double H = 5e-3;
  double q3 = 0.0, q4 = 0.0, sin_min = 1.0;
  for (int k = 0; k < kSamples; ++k) {
    const double t = period_ * k / kSamples;
    const Vec2 m2 = q_at(t - 2 * H), m1 = q_at(t - H), z = q_at(t), p1 = q_at(t + H),
               p2 = q_at(t + 2 * H);
    const Vec2 d3 = (p2 - 2.0 * p1 + 2.0 * m1 - m2) / (2.0 * H * H * H);
    const Vec2 d4 = (p2 - 4.0 * p1 + 6.0 * z - 4.0 * m1 + m2) / (H * H * H * H);
    q3 = std::max(q3, d3.cwiseAbs().maxCoeff());
    q4 = std::max(q4, d4.cwiseAbs().maxCoeff());
    sin_min = std::min(sin_min, std::sin(z(1)));
  }
  q3 *= 2.0;
  q4 *= 2.0;
  ASSERT_GT(sin_min, 0.1);  // the circle is far from the singular postures
  const double dq = ik_tolerance(kin_, std::asin(sin_min));
  const double s1 = std::cbrt(3.0 * dq / q3);
  const double s2 = std::pow(24.0 * dq / q4, 0.25);
  const double tol_v = s1 * s1 / 6.0 * q3 + dq / s1;
  const double tol_a = s2 * s2 / 12.0 * q4 + 4.0 * dq / (s2 * s2);

  for (int k = 0; k < kSamples; ++k) {
    const double t = period_ * (k + 0.37) / kSamples;
    const CartesianReference ref = circle_.at(t);
    JointReference jr;
    ASSERT_TRUE(joint_reference(kin_, ref.y, ref.ydot, ref.yddot, jr));
    const Vec2 q = q_at(t);
    EXPECT_LE((jr.q - q).cwiseAbs().maxCoeff(), 0.0) << "q_d must be the IK itself";
    const Vec2 v_fd = (q_at(t + s1) - q_at(t - s1)) / (2.0 * s1);
    const Vec2 a_fd = (q_at(t + s2) - 2.0 * q + q_at(t - s2)) / (s2 * s2);
    ASSERT_LE((jr.qdot - v_fd).cwiseAbs().maxCoeff(), tol_v) << "t = " << t;
    ASSERT_LE((jr.qddot - a_fd).cwiseAbs().maxCoeff(), tol_a) << "t = " << t;
  }
  RecordProperty("tol_qdot", std::to_string(tol_v));
  RecordProperty("tol_qddot", std::to_string(tol_a));
}

TEST_F(JointReferenceAlongCircle, ReachesTheCartesianVelocityAndAcceleration) {
  // J q_d' = y_d' and J q_d'' + Jdot(q_d, q_d') q_d' = y_d'' (the differentiated kinematics).
  for (int k = 0; k < 64; ++k) {
    const double t = period_ * k / 64.0;
    const CartesianReference ref = circle_.at(t);
    JointReference jr;
    ASSERT_TRUE(joint_reference(kin_, ref.y, ref.ydot, ref.yddot, jr));
    const Mat2 j = kin_.jacobian(jr.q);
    EXPECT_LE((j * jr.qdot - ref.ydot).norm(), 1e-14);
    EXPECT_LE((j * jr.qddot + kin_.jacobian_dot(jr.q, jr.qdot) * jr.qdot - ref.yddot).norm(),
              1e-13);
  }
}

TEST(JointReference, FailsOutsideTheReach) {
  const Kinematics kin(kRig);
  JointReference jr;
  EXPECT_FALSE(joint_reference(kin, Vec2(0.3, 0.0), Vec2::Zero(), Vec2::Zero(), jr));
}

TEST(Circle, IsThePaperCircleAndItsDerivatives) {
  const CircleTrajectory c{CircleParams{}};
  const double w = 0.30 / 0.05;  // [rad/s]
  for (double t : {0.0, 0.1, 0.5, 1.3}) {
    const CartesianReference r = c.at(t);
    EXPECT_NEAR((r.y - Vec2(0.1061, 0.1061)).norm(), 0.05, 1e-15);
    EXPECT_NEAR(r.ydot.norm(), 0.30, 1e-15);
    EXPECT_NEAR(r.yddot.norm(), 0.30 * w, 1e-14);
    EXPECT_NEAR(c.contouring_error(r.y), 0.0, 1e-15);
    // ydot and yddot are the derivatives of y (central differences, step 1e-6 s: truncation
    // s^2/6 r w^3 = 2e-12, rounding ~ eps 0.2 / s = 4e-11).
    const double s = 1e-6;
    EXPECT_LE(((c.at(t + s).y - c.at(t - s).y) / (2 * s) - r.ydot).norm(), 1e-10);
    EXPECT_LE(((c.at(t + s).ydot - c.at(t - s).ydot) / (2 * s) - r.yddot).norm(), 1e-9);
  }
  // Starts at the top of the circle, clockwise.
  EXPECT_NEAR(c.at(0.0).y(1), 0.1061 + 0.05, 1e-16);
  EXPECT_GT(c.at(0.0).ydot(0), 0.0);
  // e_C = r0 - |y - y_c|: positive inside.
  EXPECT_NEAR(c.contouring_error(Vec2(0.1061, 0.1061 + 0.04)), 0.01, 1e-15);
  EXPECT_NEAR(c.contouring_error(Vec2(0.1061 + 0.06, 0.1061)), -0.01, 1e-15);
}

// --- M-bar (44) invertible over the joint range ------------------------------------------------
//
// det M(c) = (t1 + 2 t2 c) t6 - (t3 + t2 c)(t4 + t5 c), c = cos q2 in [-1, 1]. The c^2 coefficient
// is -t2 t5 < 0, so det is concave in c and its minimum over the whole joint range lies at
// c = +-1 (q2 = 0 or pi): with Table 1, 6.30e-4 at c = 1.
TEST(Dynamics, InertiaIsInvertibleOverTheJointRange) {
  const Dynamics dyn(kPaperTheta);
  const auto& t = kPaperTheta;
  const auto det_at = [&](double c) {
    return (t[0] + 2 * t[1] * c) * t[5] - (t[2] + t[1] * c) * (t[3] + t[4] * c);
  };
  const double det_min = std::min(det_at(1.0), det_at(-1.0));
  EXPECT_GT(det_min, 6.0e-4);
  for (int k = 0; k <= 720; ++k) {
    const double q2 = -M_PI + 2.0 * M_PI * k / 720.0;
    const Mat2 m = dyn.inertia(Vec2(0.3, q2));
    const double det = m.determinant();
    EXPECT_GE(det, det_min * (1.0 - 1e-12)) << "q2 = " << q2;
    // Bounded away from zero relative to the diagonal: the coupling never comes close to
    // making M singular (the ratio is 0.70 at worst).
    EXPECT_GT(det / (m(0, 0) * m(1, 1)), 0.6) << "q2 = " << q2;
  }
  // Not symmetric (rows scaled by different motor constants, docs/paper-notes.md item 4): at q2 =
  // 0, M12 - M21 = theta3 - theta4 + theta2 - theta5 = -0.0311.
  const Mat2 m0 = dyn.inertia(Vec2(0.3, 0.0));
  EXPECT_NEAR(m0(0, 1) - m0(1, 0), t[2] - t[3] + t[1] - t[4], 1e-17);
  EXPECT_GT(std::abs(m0(0, 1) - m0(1, 0)), 0.03);
}

TEST(Dynamics, ForwardDynamicsInvertsTheModel) {
  // M qddot + C qdot + Fv qdot + f_cl = u for qddot = acceleration(q, qdot, u): checks the general
  // 2x2 solve of a non-symmetric M. Residual: cond(M) ~ 10^2 times eps times |u| ~ 10.
  const Dynamics dyn(kPaperTheta);
  for (double q2 : {-2.8, -1.0, 0.2, 1.57, 3.0}) {
    for (const Vec2& qd : {Vec2(0.0, 0.0), Vec2(2.0, -3.0), Vec2(-5.0, 0.01)}) {
      const Vec2 q(0.4, q2), u(1.5, -0.7);
      const Vec2 a = dyn.acceleration(q, qd, u);
      const Vec2 res =
          dyn.inertia(q) * a + dyn.coriolis(q, qd) * qd + dyn.viscous() * qd + dyn.coulomb(qd) - u;
      EXPECT_LE(res.cwiseAbs().maxCoeff(), 1e-12);
    }
  }
}

TEST(Dynamics, CoulombIsAsymmetricBySignOfVelocity) {
  // (47): theta9/theta10 for joint 1, theta11/theta12 for joint 2, times tanh(50 v).
  const Dynamics dyn(kPaperTheta);
  const Vec2 fp = dyn.coulomb(Vec2(1.0, 1.0));
  const Vec2 fn = dyn.coulomb(Vec2(-1.0, -1.0));
  EXPECT_DOUBLE_EQ(fp(0), kPaperTheta[8] * std::tanh(50.0));
  EXPECT_DOUBLE_EQ(fn(0), -kPaperTheta[9] * std::tanh(50.0));
  EXPECT_DOUBLE_EQ(fp(1), kPaperTheta[10] * std::tanh(50.0));
  EXPECT_DOUBLE_EQ(fn(1), -kPaperTheta[11] * std::tanh(50.0));
  EXPECT_EQ(dyn.coulomb(Vec2::Zero()), Vec2::Zero());
  EXPECT_DOUBLE_EQ(dyn.coulomb(Vec2(0.01, 0.0))(0), kPaperTheta[8] * std::tanh(0.5));
}

TEST(Dynamics, TableOneValues) {
  const ThetaVector table1 = {0.0480, 0.0037, 0.0033, 0.0161, 0.0220, 0.0162,
                              0.0070, 0.0071, 0.0571, 0.0067, 0.0554, 0.0105};
  EXPECT_EQ(kPaperTheta, table1);
  EXPECT_DOUBLE_EQ(RigParams{}.l1_m, 0.115);
  EXPECT_DOUBLE_EQ(RigParams{}.l2_m, 0.130);
}

}  // namespace
}  // namespace armctl
