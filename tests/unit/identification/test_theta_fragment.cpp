// The identified-theta fragment (identification/theta_fragment.h): written and read back, the
// refusals naming the key, and the text-preserving merge of theta into a configuration
// (config/sim.yaml's two-line flow list, block lists, commented-out and absent keys, a flow
// mapping's YAML round trip, a merge that cannot be valid).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "config/config.h"
#include "identification/theta_fragment.h"
#include "support/test_support.h"

namespace armctl {
namespace theta_fragment_test {  // unity builds: these helpers' names are this file's own
namespace {

std::string sim_yaml() { return test::file_text(ARMCTL_SOURCE_DIR "/config/sim.yaml"); }

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

// Digits beyond %.6g and beyond any short decimal, so that only an exact writer round-trips;
// near Table 1, so that it is an arm (model/physical_theta.h).
const ThetaVector kTheta = {0.0481234567891, 0.00371, (0.1 + 0.2) / 100,
                            0.0161,          0.022,   0.0162,
                            0.00700000001,   0.0071,  0.0571,
                            0.0067,          0.0554,  0.0105};

// Every entry positive, but det M-bar < 0 at q2 = 0: no arm.
ThetaVector no_arm() {
  ThetaVector t = kTheta;
  t[4] = 0.2;
  return t;
}

IdentifiedTheta identified() {
  IdentifiedTheta id;
  id.theta = kTheta;
  for (std::size_t i = 0; i < id.std_error.size(); ++i) id.std_error[i] = 1e-4 * double(i + 1);
  id.condition_number = 23.4;
  id.rows = 4200;
  id.runs = {"run.csv", "runs/second run.csv"};
  id.consistent = false;
  id.warnings = {"theta_3 is \"small\": 0.3 of its sigma", "a: b, [c]"};
  id.for_plant = true;
  return id;
}

// The message of the IdentifyError that f throws ("" and a failure if none).
template <class F>
std::string identify_error(F f) {
  try {
    f();
  } catch (const IdentifyError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no IdentifyError";
  return "";
}

std::string config_error(const ConfigResult& r) { return r.errors.empty() ? "" : r.errors[0]; }

// ---- the fragment ----------------------------------------------------------------------------

TEST(ThetaFragment, RoundTripsWithinSixDigits) {
  const IdentifiedTheta id = identified();
  const std::string text = theta_fragment(id, "armctl identify fit: 2 runs\nsecond line");
  EXPECT_EQ(text.rfind("# armctl identify fit: 2 runs\n# second line\nmodel:\n  theta: [", 0), 0u)
      << text;
  EXPECT_NE(text.find("0.0481235"), std::string::npos) << "%.6g: " << text;
  const IdentifiedTheta back = parse_theta_fragment(text, "fit.yaml");
  for (std::size_t i = 0; i < kTheta.size(); ++i) {
    char six[32];
    std::snprintf(six, sizeof six, "%.6g", kTheta[i]);
    EXPECT_EQ(back.theta[i], std::stod(six)) << i;
    EXPECT_NEAR(back.theta[i], kTheta[i], 5e-6 * kTheta[i]) << i;
    EXPECT_NEAR(back.std_error[i], id.std_error[i], 1e-12) << i;
  }
  EXPECT_EQ(back.condition_number, 23.4);
  EXPECT_EQ(back.rows, 4200u);
  EXPECT_EQ(back.runs, id.runs);
  EXPECT_EQ(back.warnings, id.warnings);
  EXPECT_FALSE(back.consistent);
  EXPECT_TRUE(back.for_plant);

  IdentifiedTheta model_only = id;
  model_only.for_plant = false;
  model_only.consistent = true;
  model_only.warnings.clear();
  const std::string t2 = theta_fragment(model_only, "");
  EXPECT_EQ(t2.find("plant:"), std::string::npos) << t2;
  EXPECT_NE(t2.find("  warnings: []"), std::string::npos) << t2;
  const IdentifiedTheta b2 = parse_theta_fragment(t2, "fit.yaml");
  EXPECT_FALSE(b2.for_plant);
  EXPECT_TRUE(b2.consistent);
  EXPECT_TRUE(b2.warnings.empty());
}

TEST(ThetaFragment, CarriesTheResidualAndItsFloorPerJoint) {
  IdentifiedTheta id = identified();
  EXPECT_EQ(theta_fragment(id, "").find("residual"), std::string::npos) << "no check, no figures";
  id.residual_rms_V = {0.003, 0.0012};
  id.residual_floor_V = {0.002, 0.0010};
  const std::string text = theta_fragment(id, "");
  EXPECT_NE(text.find("  residual_to_floor: [1.5, 1.2]\n"), std::string::npos) << text;
  const IdentifiedTheta back = parse_theta_fragment(text, "fit.yaml");
  EXPECT_EQ(back.residual_rms_V, id.residual_rms_V);
  EXPECT_EQ(back.residual_floor_V, id.residual_floor_V);
  const std::string bad =
      text.substr(0, text.find("  residual_floor_V:")) + "  residual_floor_V: [0.002, -1]\n";
  EXPECT_NE(identify_error([&] {
              (void)parse_theta_fragment(bad, "fit.yaml");
            }).find("identification.residual_floor_V"),
            std::string::npos);
}

TEST(ThetaFragment, RefusesWhatIsNotAFragmentNamingTheKey) {
  const std::string theta12 = "[1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12]";
  const std::string ident = "identification:\n  theta_std_error: " + theta12 + "\n";
  const auto refusal = [](const std::string& text) {
    return identify_error([&] { (void)parse_theta_fragment(text, "f.yaml"); });
  };
  const auto expect_in = [](const std::string& what, const std::string& needle) {
    EXPECT_NE(what.find(needle), std::string::npos) << what;
    EXPECT_EQ(what.rfind("f.yaml: ", 0), 0u) << what;
  };
  expect_in(refusal(ident), "model.theta: missing");
  expect_in(refusal("model:\n  theta: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11]\n" + ident),
            "model.theta: expected a list of 12 positive numbers, got 11 items");
  expect_in(refusal("model:\n  theta: [1, 2, -3, 4, 5, 6, 7, 8, 9, 10, 11, 12]\n" + ident),
            "model.theta: theta_3 is '-3': expected a positive finite number");
  expect_in(refusal("model:\n  theta: [.nan, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12]\n" + ident),
            "model.theta: theta_1 is '.nan'");
  expect_in(refusal("model:\n  theta: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, .inf]\n" + ident),
            "model.theta: theta_12 is '.inf'");
  expect_in(refusal("model:\n  theta: [0, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12]\n" + ident),
            "model.theta: theta_1 is '0'");
  // One sign at most: "+-0" is not a number (it is not -0, which a standard error may be).
  expect_in(refusal("model:\n  theta: " + theta12 +
                    "\nidentification:\n  theta_std_error: [+-0, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, "
                    "12]\n"),
            "identification.theta_std_error: theta_1 is '+-0': expected a non-negative finite "
            "number");
  expect_in(refusal("model:\n  theta: " + theta12 + "\n"),
            "identification.theta_std_error: missing");
  expect_in(refusal("model:\n  theta: " + theta12 + "\nidentification:\n  rows: 3\n"),
            "identification.theta_std_error: missing");
  expect_in(refusal("model:\n  theta: " + theta12 +
                    "\nidentification:\n  theta_std_error: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, "
                    "-1]\n"),
            "identification.theta_std_error: theta_12 is '-1': expected a non-negative");
  expect_in(refusal("- 1\n- 2\n"), "expected a theta fragment");
  expect_in(refusal("just text\n"), "expected a theta fragment");
  expect_in(refusal("model: [\n"), "not YAML");
  expect_in(refusal("model:\n  theta: " + theta12 +
                    "\nplant:\n  theta: " + "[2, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12]\n" + ident),
            "plant.theta: differs from model.theta");
  expect_in(refusal("model:\n  theta: " + theta12 + "\n  l1_m: 0.1\n" + ident),
            "model.l1_m: not a key of a theta fragment");
  expect_in(refusal("model:\n  theta: " + theta12 + "\n" + ident + "  rows: many\n"),
            "identification.rows: expected a count of rows");
  expect_in(refusal("model:\n  theta: \"" + theta12 + "\"\n" + ident),
            "model.theta: expected a list of 12 positive numbers");
}

// identification.consistent: true is what the writer claims; the reader checks the theta again.
TEST(ThetaFragment, ConsistentTrueIsCheckedNotTrusted) {
  IdentifiedTheta lie = identified();
  lie.theta = no_arm();
  lie.consistent = true;
  lie.warnings.clear();
  const std::string text = theta_fragment(lie, "");
  ASSERT_NE(text.find("  consistent: true"), std::string::npos) << text;
  const std::string e = identify_error([&] { (void)parse_theta_fragment(text, "fit.yaml"); });
  EXPECT_EQ(e.rfind("fit.yaml: model.theta: not a physical arm: det M-bar = ", 0), 0u) << e;
  EXPECT_NE(e.find("at q2 = 0.0 deg"), std::string::npos) << e;
  EXPECT_NE(e.find("(identification.consistent: true says otherwise)"), std::string::npos) << e;
  // A fragment that says consistent: false of an arm is read (its own flag kept).
  EXPECT_FALSE(parse_theta_fragment(theta_fragment(identified(), ""), "fit.yaml").consistent);
}

// ---- the merge -------------------------------------------------------------------------------

TEST(ThetaMerge, RefusesAThetaThatIsNoArm) {
  for (const bool plant : {false, true}) {
    const std::string e =
        identify_error([&] { (void)merge_theta(sim_yaml(), no_arm(), plant, "merged.yaml"); });
    EXPECT_EQ(e.rfind("merged.yaml: the merged configuration is not valid: merged.yaml:", 0), 0u)
        << e;
    EXPECT_NE(e.find(": model.theta: det M-bar = "), std::string::npos) << e;
  }
}

TEST(ThetaMerge, ReplacesSimYamlsTwoLineListKeepingEverythingElse) {
  const std::string text = sim_yaml();
  const std::string merged = merge_theta(text, kTheta, false, "merged.yaml");
  const ConfigResult r = parse_config(merged, "merged.yaml");
  ASSERT_TRUE(r.config) << config_error(r);
  EXPECT_EQ(r.config->model.theta, kTheta);
  EXPECT_EQ(r.config->plant.theta, kTheta) << "plant.theta still defaults to model.theta";
  EXPECT_NE(merged.find("  # theta_1..theta_6 [kg m V/N], theta_7..8 [V s/rad], theta_9..12 [V]"),
            std::string::npos);
  EXPECT_NE(merged.find("model:                   # what the controllers believe"),
            std::string::npos);
  EXPECT_NE(merged.find("  # theta: [...]         # the plant's own Table 1"), std::string::npos);
  EXPECT_EQ(merged.find("0.0480, 0.0037"), std::string::npos) << "the old list is gone";
  // Still two lines (theta_1..6, theta_7..12, the continuation under the first number): the only
  // two lines that differ.
  const auto a = lines_of(text), b = lines_of(merged);
  ASSERT_EQ(a.size(), b.size());
  std::vector<std::size_t> differ;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i] != b[i]) differ.push_back(i);
  }
  ASSERT_EQ(differ.size(), 2u);
  EXPECT_EQ(b[differ[0]].rfind("  theta: [0.0481234567891, 0.00371, 0.0030000000000000005,", 0), 0u)
      << b[differ[0]];
  EXPECT_EQ(b[differ[1]], "          0.00700000001, 0.0071, 0.0571, 0.0067, 0.0554, 0.0105]");
}

TEST(ThetaMerge, PlantInsertsThetaAsTheFirstChildOfPlant) {
  const std::string text = sim_yaml();
  const std::string merged = merge_theta(text, kTheta, true, "merged.yaml");
  const ConfigResult r = parse_config(merged, "merged.yaml");
  ASSERT_TRUE(r.config) << config_error(r);
  EXPECT_EQ(r.config->model.theta, kTheta);
  EXPECT_EQ(r.config->plant.theta, kTheta);
  const auto a = lines_of(text), b = lines_of(merged);
  ASSERT_EQ(b.size(), a.size() + 2) << "plant.theta on two lines (too long for one)";
  std::size_t plant = 0;
  while (plant < b.size() && b[plant].rfind("plant:", 0) != 0) ++plant;
  ASSERT_LT(plant + 3, b.size());
  EXPECT_EQ(b[plant + 1].rfind("  theta: [0.0481234567891,", 0), 0u) << b[plant + 1];
  EXPECT_EQ(b[plant + 2].rfind("          0.00700000001,", 0), 0u) << b[plant + 2];
  EXPECT_EQ(b[plant + 3].rfind("  # theta: [...]", 0), 0u) << "the commented line stays";
}

TEST(ThetaMerge, BlockListsKeepTheirLayoutAndItemComments) {
  std::string text = sim_yaml();
  const std::string flow =
      "  theta: [0.0480, 0.0037, 0.0033, 0.0161, 0.0220, 0.0162,\n"
      "          0.0070, 0.0071, 0.0571, 0.0067, 0.0554, 0.0105]\n";
  ASSERT_NE(text.find(flow), std::string::npos);
  std::string block = "  theta:   # Table 1\n";
  // Table 1 to two decimals: an arm (det M-bar > 0) whose loop the paper's gains keep stable.
  const std::array<const char*, 12> values = {"0.05", "0.01", "0.01", "0.02", "0.02", "0.02",
                                              "0.01", "0.01", "0.06", "0.01", "0.06", "0.01"};
  for (int i = 1; i <= 12; ++i) {
    if (i == 7) block += "    # friction\n";
    block += std::string("    - ") + values[static_cast<std::size_t>(i - 1)] + "   # theta_" +
             std::to_string(i) + "\n";
  }
  text.replace(text.find(flow), flow.size(), block);
  ASSERT_TRUE(parse_config(text, "block.yaml").config)
      << config_error(parse_config(text, "block.yaml"));
  const std::string merged = merge_theta(text, kTheta, false, "m.yaml");
  const ConfigResult r = parse_config(merged, "m.yaml");
  ASSERT_TRUE(r.config) << config_error(r);
  EXPECT_EQ(r.config->model.theta, kTheta);
  EXPECT_EQ(lines_of(merged).size(), lines_of(text).size());
  // Each comment stays at its column (13), or one space after a longer number.
  EXPECT_NE(merged.find("  theta:   # Table 1\n    - 0.0481234567891 # theta_1\n"),
            std::string::npos)
      << merged;
  EXPECT_NE(merged.find("    - 0.022  # theta_5\n"), std::string::npos);
  EXPECT_NE(merged.find("    # friction\n    - 0.00700000001 # theta_7\n"), std::string::npos);
  EXPECT_NE(merged.find("    - 0.0105 # theta_12\n"), std::string::npos);
}

TEST(ThetaMerge, OneLineListKeepsItsTrailingComment) {
  std::string text = sim_yaml();
  const std::string flow =
      "  theta: [0.0480, 0.0037, 0.0033, 0.0161, 0.0220, 0.0162,\n"
      "          0.0070, 0.0071, 0.0571, 0.0067, 0.0554, 0.0105]\n";
  text.replace(text.find(flow), flow.size(),
               "  theta: [0.048, 0.0037, 0.0033, 0.0161, 0.022, 0.0162, 0.007, 0.0071, 0.0571, "
               "0.0067, 0.0554, 0.0105]  # from the paper\n");
  ASSERT_TRUE(parse_config(text, "one.yaml").config);
  ThetaVector theta = kPaperTheta;
  theta[0] = 0.05;
  const std::string merged = merge_theta(text, theta, false, "m.yaml");
  // The comment stays at its column (the list is one character shorter now).
  EXPECT_NE(merged.find("  theta: [0.05, 0.0037, 0.0033, 0.0161, 0.022, 0.0162, 0.007, 0.0071, "
                        "0.0571, 0.0067, 0.0554, 0.0105]   # from the paper\n"),
            std::string::npos)
      << merged;
  EXPECT_EQ(lines_of(merged).size(), lines_of(text).size());
  const ConfigResult r = parse_config(merged, "m.yaml");
  ASSERT_TRUE(r.config) << config_error(r);
  EXPECT_EQ(r.config->model.theta, theta);
}

TEST(ThetaMerge, InsertsWhereTheKeyOrTheSectionIsAbsent) {
  const std::string base = sim_yaml();
  const std::string flow =
      "  theta: [0.0480, 0.0037, 0.0033, 0.0161, 0.0220, 0.0162,\n"
      "          0.0070, 0.0071, 0.0571, 0.0067, 0.0554, 0.0105]\n";
  // model: without theta: inserted right under the header, at the children's indent.
  std::string no_key = base;
  no_key.erase(no_key.find(flow), flow.size());
  const std::string m1 = merge_theta(no_key, kTheta, false, "m1.yaml");
  EXPECT_NE(m1.find("# what the controllers believe: Section 4.1 and Table 1\n"
                    "  theta: [0.0481234567891,"),
            std::string::npos)
      << m1;
  const ConfigResult r1 = parse_config(m1, "m1.yaml");
  ASSERT_TRUE(r1.config) << config_error(r1);
  EXPECT_EQ(r1.config->model.theta, kTheta);

  // No plant: section at all: appended at the end.
  std::string no_plant = base;
  const auto from = no_plant.find("plant:");
  no_plant.erase(from, no_plant.find("controller:") - from);
  ASSERT_TRUE(parse_config(no_plant, "np.yaml").config);
  const std::string m2 = merge_theta(no_plant, kTheta, true, "m2.yaml");
  EXPECT_NE(m2.find("\n\nplant:\n  theta: [0.0481234567891,"), std::string::npos) << m2;
  EXPECT_EQ(m2.rfind("0.0105]\n"), m2.size() - 8) << "at the end";
  const ConfigResult r2 = parse_config(m2, "m2.yaml");
  ASSERT_TRUE(r2.config) << config_error(r2);
  EXPECT_EQ(r2.config->plant.theta, kTheta);
  EXPECT_EQ(r2.config->model.theta, kTheta);

  // No model: section: a new one.
  const std::string minimal = "hal:\n  backend: sim\n";
  ASSERT_TRUE(parse_config(minimal, "min.yaml").config);
  const std::string m3 = merge_theta(minimal, kTheta, true, "m3.yaml");
  EXPECT_EQ(m3.rfind("hal:\n  backend: sim\n\nmodel:\n  theta: [", 0), 0u) << m3;
  const ConfigResult r3 = parse_config(m3, "m3.yaml");
  ASSERT_TRUE(r3.config) << config_error(r3);
  EXPECT_EQ(r3.config->model.theta, kTheta);
  EXPECT_EQ(r3.config->plant.theta, kTheta);
}

TEST(ThetaMerge, FlowMappingsFallBackToAYamlRoundTrip) {
  const std::string text =
      "model: {l1_m: 0.115, theta: [0.048, 0.0037, 0.0033, 0.0161, 0.022, 0.0162, 0.007, 0.0071, "
      "0.0571, 0.0067, 0.0554, 0.0105]}\n";
  ASSERT_TRUE(parse_config(text, "flow.yaml").config) << config_error(parse_config(text, "f"));
  const ConfigResult r = parse_config(merge_theta(text, kTheta, true, "f.yaml"), "f.yaml");
  ASSERT_TRUE(r.config) << config_error(r);
  EXPECT_EQ(r.config->model.theta, kTheta);
  EXPECT_EQ(r.config->plant.theta, kTheta);
  EXPECT_EQ(r.config->model.l1_m, 0.115);
}

TEST(ThetaMerge, RefusesAMergeThatCannotBeValid) {
  const std::string broken = "model:\n  theta: [1, 2\nloop: {\n";
  const std::string e1 =
      identify_error([&] { (void)merge_theta(broken, kTheta, false, "b.yaml"); });
  EXPECT_NE(e1.find("b.yaml: the merged configuration is not valid"), std::string::npos) << e1;
  ThetaVector negative = kTheta;
  negative[4] = -0.01;
  const std::string e2 =
      identify_error([&] { (void)merge_theta(sim_yaml(), negative, false, "n.yaml"); });
  EXPECT_NE(e2.find("model.theta"), std::string::npos) << e2;
}

}  // namespace
}  // namespace theta_fragment_test
}  // namespace armctl
