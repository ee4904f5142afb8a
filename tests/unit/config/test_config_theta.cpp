// The configuration refuses a model.theta or plant.theta that is no arm (model/physical_theta.h:
// every entry positive but M-bar (44) not positive definite at some q2, or a negative friction)
// at the key's file:line:col, naming the parameter; Table 1 and a plant of its own pass.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

#include "config/config.h"
#include "model/rig_params.h"
#include "support/test_support.h"
#include "support/theta_cases.h"

namespace armctl {
namespace config_theta_test {  // unity builds: these helpers' names are this file's own
namespace {

using test::det_negative_at_zero;
using test::joined;

std::string theta_text(const ThetaVector& t) {
  std::string s = "[";
  for (std::size_t k = 0; k < t.size(); ++k) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%s%.6g", k ? ", " : "", t[k]);
    s += buf;
  }
  return s + "]";
}

std::vector<std::string> errors_of(const std::string& text) {
  const ConfigResult r = parse_config(text, "sim.yaml");
  EXPECT_FALSE(r.config) << "accepted:\n" << text;
  return r.errors;
}

TEST(ConfigTheta, ModelThetaNotPositiveDefiniteIsRefusedAtTheKey) {
  const std::vector<std::string> e =
      errors_of("# an arm that is none\nmodel:\n  l1_m: 0.115\n  theta: " +
                theta_text(det_negative_at_zero()) + "\n");
  ASSERT_EQ(e.size(), 1u) << joined(e);
  EXPECT_EQ(e[0].rfind("sim.yaml:4:10: model.theta: det M-bar = (theta_1 + 2 theta_2 cos q2) "
                       "theta_6 - ",
                       0),
            0u)
      << e[0];
  EXPECT_NE(e[0].find("is -0.0006152 at q2 = 0.0 deg"), std::string::npos) << e[0];
}

TEST(ConfigTheta, PlantThetaNotPositiveDefiniteIsRefusedAtTheKey) {
  const std::vector<std::string> e =
      errors_of("plant:\n  substeps: 4\n  theta: " + theta_text(det_negative_at_zero()) + "\n");
  ASSERT_EQ(e.size(), 1u) << joined(e);
  EXPECT_EQ(e[0].rfind("sim.yaml:3:10: plant.theta: det M-bar = ", 0), 0u) << e[0];
}

TEST(ConfigTheta, NegativeFrictionIsRefusedNamingTheParameter) {
  ThetaVector t = kPaperTheta;
  t[6] = -0.007;
  t[11] = -0.0105;
  const std::vector<std::string> e = errors_of("model:\n  theta: " + theta_text(t) + "\n");
  ASSERT_EQ(e.size(), 2u) << joined(e);
  EXPECT_EQ(e[0],
            "sim.yaml:2:10: model.theta: theta_7 = -0.007 is not positive (the viscous friction "
            "of joint 1)");
  EXPECT_EQ(e[1],
            "sim.yaml:2:10: model.theta: theta_12 = -0.0105 is not positive (the Coulomb "
            "friction of joint 2, qdot < 0)");
}

TEST(ConfigTheta, TheShippedThetaAndAPlantOfItsOwnPass) {
  ThetaVector heavier = kPaperTheta;
  for (double& x : heavier) x *= 1.2;
  const ConfigResult r = parse_config("plant:\n  theta: " + theta_text(heavier) + "\n", "sim.yaml");
  ASSERT_TRUE(r.config) << joined(r.errors);
  EXPECT_EQ(r.config->model.theta, kPaperTheta);
  EXPECT_NEAR(r.config->plant.theta[0], 0.0576, 1e-12);
}

}  // namespace
}  // namespace config_theta_test
}  // namespace armctl
