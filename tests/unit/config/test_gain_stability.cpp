// The gains' stability criterion (config/gain_stability.h): the paper's gains pass, a typo's
// 1e6 does not, just past the boundary does not, and a file is refused naming the gain, its
// value and the bound.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "config/config.h"
#include "config/gain_stability.h"
#include "control/inverse_dynamics.h"
#include "control/synthetic_velocity.h"
#include "support/test_support.h"

namespace armctl {
namespace {

constexpr double kLoopPeriod_s = 1e-3;  // [s]

double sv_radius(const SyntheticVelocityGains& g) {
  return synthetic_velocity_spectral_radius(RigParams{}, g, LimitsConfig{}, kLoopPeriod_s);
}

// The largest value of one gain element that keeps the criterion below 1, the rest the paper's.
template <class Gains, class Radius>
double boundary(Vec2 Gains::*m, const Radius& radius) {
  Gains g;
  double lo = (g.*m)(0), hi = lo;
  do {
    hi *= 2.0;
    (g.*m)(0) = hi;
  } while (radius(g) < 1.0);
  for (int k = 0; k < 80; ++k) {
    (g.*m)(0) = 0.5 * (lo + hi);
    (radius(g) < 1.0 ? lo : hi) = (g.*m)(0);
  }
  return lo;
}

TEST(GainStability, ThePapersGainsAreStableAtOneKilohertz) {
  EXPECT_LT(sv_radius(SyntheticVelocityGains{}), 1.0);
  EXPECT_LT(inverse_dynamics_spectral_radius(InverseDynamicsGains{}, kLoopPeriod_s), 1.0);
  const auto shipped = test::shipped_sim_config();
  ASSERT_TRUE(shipped);
  EXPECT_FALSE(unstable_gains(*shipped, ControllerConfig{}));
}

TEST(GainStability, AMillionIsUnstableForEveryGain) {
  SyntheticVelocityGains kp, ki, ko;
  kp.kp = {1e6, 1e6};
  ki.ki = {1e6, 1e6};
  ko.ko = {1e6, 1e6};
  EXPECT_GT(sv_radius(kp), 1.0);
  EXPECT_GT(sv_radius(ki), 1.0);
  EXPECT_GT(sv_radius(ko), 1.0);
  InverseDynamicsGains idp, idv;
  idp.kp = {1e6, 1e6};
  idv.kv = {1e6, 1e6};
  EXPECT_GT(inverse_dynamics_spectral_radius(idp, kLoopPeriod_s), 1.0);
  EXPECT_GT(inverse_dynamics_spectral_radius(idv, kLoopPeriod_s), 1.0);
}

// The inverse-dynamics criterion against the characteristic polynomial of the same loop written
// in z: the ZOH double integrator T^2 (z + 1) / (2 (z - 1)^2) under a = -(Kp + Kv (1 - 1/z) / T) e,
//   z^3 + (-2 + T^2/2 (Kp + Kv/T)) z^2 + (1 + T^2/2 Kp) z - T/2 Kv = 0.
TEST(GainStability, InverseDynamicsMatchesItsCharacteristicPolynomial) {
  for (const double kp : {100.0, 1e4, 4e5, 1e6}) {
    for (const double kv : {20.0, 500.0, 1900.0}) {
      const double c2 = -2.0 + 0.5 * kLoopPeriod_s * kLoopPeriod_s * (kp + kv / kLoopPeriod_s),
                   c1 = 1.0 + 0.5 * kLoopPeriod_s * kLoopPeriod_s * kp,
                   c0 = -0.5 * kLoopPeriod_s * kv;
      Eigen::Matrix3d companion;
      companion << -c2, -c1, -c0, 1, 0, 0, 0, 1, 0;
      const double roots = companion.eigenvalues().cwiseAbs().maxCoeff();
      InverseDynamicsGains g;
      g.kp = {kp, kp};
      g.kv = {kv, kv};
      EXPECT_NEAR(inverse_dynamics_spectral_radius(g, kLoopPeriod_s), roots, 1e-9 * roots)
          << "Kp " << kp << " Kv " << kv;
    }
  }
}

TEST(GainStability, JustPastTheSyntheticVelocityBoundaryIsUnstable) {
  const double kp_max = boundary<SyntheticVelocityGains>(&SyntheticVelocityGains::kp, sv_radius);
  // The velocity loop's gain T Kp' / m at the boundary is of order 1 (joint 1: m11 ~ 0.05).
  EXPECT_GT(kp_max, 20.0);
  EXPECT_LT(kp_max, 200.0);
  SyntheticVelocityGains g;
  g.kp(0) = kp_max * 1.001;
  EXPECT_GT(sv_radius(g), 1.0) << "just past the boundary";
  g.kp(0) = kp_max * 0.999;
  EXPECT_LT(sv_radius(g), 1.0);
  const double ki_max = boundary<SyntheticVelocityGains>(&SyntheticVelocityGains::ki, sv_radius);
  g = SyntheticVelocityGains{};
  g.ki(0) = ki_max * 1.001;
  EXPECT_GT(sv_radius(g), 1.0);
  g.ki(0) = ki_max * 0.999;
  EXPECT_LT(sv_radius(g), 1.0);
}

TEST(GainStability, ARefusalNamesTheGainItsValueAndTheBound) {
  const auto shipped = test::shipped_sim_config();
  ASSERT_TRUE(shipped);
  const double kp_max = boundary<SyntheticVelocityGains>(&SyntheticVelocityGains::kp, sv_radius);
  Config c = *shipped;
  c.controller.synthetic_velocity.kp(0) = kp_max * 1.01;
  const GainRefusal r = unstable_gains(c, ControllerConfig{});
  ASSERT_TRUE(r);
  EXPECT_EQ(r.key, "controller.synthetic_velocity.Kp");
  char bound[32];
  std::snprintf(bound, sizeof bound, "%.4g", kp_max);
  EXPECT_NE(r.what.find("joint 1: "), std::string::npos) << r.what;
  EXPECT_NE(r.what.find("makes the loop unstable at loop.period_s = 0.001 s"), std::string::npos)
      << r.what;
  EXPECT_NE(r.what.find(std::string("must stay below ") + bound + " V s/rad"), std::string::npos)
      << r.what << " (bound " << bound << ")";
}

TEST(GainStability, AFileWithAnUnstableGainInRangeIsRefusedAtItsLine) {
  std::string text = test::file_text(test::source_path("config/sim.yaml"));
  const std::string line = "    Kp: [0.8, 0.8]           # Kp' [V s/rad]";
  const auto at = text.find(line);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, line.size(), "    Kp: [0.8, 80]");
  const auto line_no = 1 + std::count(text.begin(), text.begin() + static_cast<long>(at), '\n');
  const ConfigResult res = parse_config(text, "unstable.yaml");
  ASSERT_FALSE(res.config);
  ASSERT_EQ(res.errors.size(), 1u);
  EXPECT_NE(res.errors[0].find("controller.synthetic_velocity.Kp: joint 2: 80 V s/rad makes the "
                               "loop unstable"),
            std::string::npos)
      << res.errors[0];
  EXPECT_EQ(res.errors[0].rfind("unstable.yaml:" + std::to_string(line_no) + ":9: ", 0), 0u)
      << res.errors[0];
}

TEST(GainStability, GainsOutsideTheirPhysicalRangeAreRefusedNamingIt) {
  std::string text = test::file_text(test::source_path("config/sim.yaml"));
  const std::string line = "    Kp: [0.8, 0.8]           # Kp' [V s/rad]";
  const auto at = text.find(line);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, line.size(), "    Kp: [1e6, 0.8]");
  const ConfigResult res = parse_config(text, "typo.yaml");
  ASSERT_FALSE(res.config);
  ASSERT_FALSE(res.errors.empty());
  EXPECT_NE(res.errors[0].find("controller.synthetic_velocity.Kp: expected 2 positive numbers up "
                               "to 100 [V s/rad]"),
            std::string::npos)
      << res.errors[0];
}

}  // namespace
}  // namespace armctl
