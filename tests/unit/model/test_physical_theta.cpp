// Whether a theta can be an arm (model/physical_theta.h): Table 1 passes; a theta with every
// entry positive but M-bar (44) not positive definite at some q2 is refused naming the q2; a
// negative friction is refused naming the parameter; the closed form agrees with a dense
// sampling of q2.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "model/physical_theta.h"
#include "support/test_support.h"
#include "support/theta_cases.h"

namespace armctl {
namespace physical_theta_test {  // unity builds: these helpers' names are this file's own
namespace {

using test::det_negative_at_zero;
using test::joined;

bool has(const std::vector<std::string>& problems, const std::string& needle) {
  for (const std::string& p : problems) {
    if (p.find(needle) != std::string::npos) return true;
  }
  return false;
}

TEST(PhysicalTheta, TableOnePasses) {
  EXPECT_TRUE(physical_theta_problems(kPaperTheta).empty())
      << joined(physical_theta_problems(kPaperTheta));
}

TEST(PhysicalTheta, AllPositiveButNotPositiveDefiniteIsRefusedNamingTheAngle) {
  const std::vector<std::string> at_zero = physical_theta_problems(det_negative_at_zero());
  ASSERT_EQ(at_zero.size(), 1u) << joined(at_zero);
  EXPECT_EQ(at_zero[0].rfind("det M-bar = (theta_1 + 2 theta_2 cos q2) theta_6 - (theta_3 + "
                             "theta_2 cos q2) (theta_4 + theta_5 cos q2) is -0.0006152 at q2 = "
                             "0.0 deg",
                             0),
            0u)
      << at_zero[0];
  EXPECT_TRUE(has(at_zero, "not positive definite there")) << at_zero[0];

  // Negative at q2 = 180 deg only: theta_2 = 0.02, theta_5 = 0.03.
  ThetaVector at_pi = kPaperTheta;
  at_pi[1] = 0.02;
  at_pi[4] = 0.03;
  const std::vector<std::string> w = physical_theta_problems(at_pi);
  ASSERT_EQ(w.size(), 1u) << joined(w);
  EXPECT_TRUE(has(w, "at q2 = 180.0 deg")) << w[0];

  // M-bar_11 = theta_1 + 2 theta_2 cos q2 < 0 at q2 = 180 deg.
  ThetaVector diagonal = kPaperTheta;
  diagonal[1] = 0.03;
  EXPECT_TRUE(has(physical_theta_problems(diagonal),
                  "M-bar_11 = theta_1 + 2 theta_2 cos q2 is -0.012 at q2 = 180 deg"))
      << joined(physical_theta_problems(diagonal));
}

TEST(PhysicalTheta, NegativeOrNonFiniteEntriesAreRefusedNamingTheParameter) {
  ThetaVector t = kPaperTheta;
  t[8] = -0.0571;
  const std::vector<std::string> coulomb = physical_theta_problems(t);
  ASSERT_EQ(coulomb.size(), 1u) << joined(coulomb);
  EXPECT_EQ(coulomb[0],
            "theta_9 = -0.0571 is not positive (the Coulomb friction of joint 1, qdot > 0)");
  t = kPaperTheta;
  t[6] = 0.0;
  EXPECT_TRUE(has(physical_theta_problems(t),
                  "theta_7 = 0 is not positive (the viscous friction of joint 1)"));
  t = kPaperTheta;
  t[7] = std::nan("");
  EXPECT_TRUE(has(physical_theta_problems(t), "theta_8 = nan is not a finite number"));
}

// The closed form against det M-bar sampled at 20001 values of cos q2, over random thetas of
// either sign on the coupling terms (so that the parabola opens either way and its vertex, when
// it is the minimum, lies anywhere in [-1, 1]); the few whose minimum is within rounding of 0
// are left out.
TEST(PhysicalTheta, ClosedFormAgreesWithADenseSamplingOfQ2) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> log_scale(-1.5, 1.5);
  std::bernoulli_distribution flip(0.3);
  int refused = 0, passed = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    ThetaVector t = kPaperTheta;
    for (std::size_t k = 0; k < 6; ++k) {
      t[k] *= std::exp(log_scale(rng));
      if (k >= 1 && k <= 4 && flip(rng)) t[k] = -t[k];
    }
    double m11_min = 1e300, det_min = 1e300, scale = 0.0;
    for (int i = 0; i <= 20000; ++i) {
      const double c = -1.0 + i * 1e-4;
      const double m11 = t[0] + 2.0 * t[1] * c;
      const double det = m11 * t[5] - (t[2] + t[1] * c) * (t[3] + t[4] * c);
      m11_min = std::min(m11_min, m11);
      det_min = std::min(det_min, det);
      scale =
          std::max(scale, std::abs(m11 * t[5]) + std::abs((t[2] + t[1] * c) * (t[3] + t[4] * c)));
    }
    if (std::abs(det_min) < 1e-6 * scale || std::abs(m11_min) < 1e-6 * t[0]) continue;
    const std::vector<std::string> w = physical_theta_problems(t);
    EXPECT_EQ(has(w, "det M-bar"), det_min <= 0.0) << "trial " << trial << ": " << joined(w);
    EXPECT_EQ(has(w, "M-bar_11 = theta_1"), m11_min <= 0.0)
        << "trial " << trial << ": " << joined(w);
    (det_min <= 0.0 ? refused : passed)++;
  }
  EXPECT_GT(refused, 100);  // both outcomes well represented
  EXPECT_GT(passed, 100);
}

}  // namespace
}  // namespace physical_theta_test
}  // namespace armctl
