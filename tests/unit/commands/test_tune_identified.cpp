// `armctl tune --mismatch-from theta.yaml`: the five plants of an identified theta (its value,
// -+ K sigma on every parameter, the two inertia/friction corners, clamped at a floor), the flag's
// usage errors, run_tune ranking by the worst of the five, and the command's JSON and fragment
// naming the plants.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <string>
#include <vector>

#include "base/json.h"
#include "cli/cli.h"
#include "commands/tune_cmd.h"
#include "config/config.h"
#include "identification/theta_fragment.h"
#include "tuning/evaluation.h"
#include "tuning/gain_space.h"

namespace armctl {
namespace tune_identified_test {  // unity builds: these helpers' names are this file's own
namespace {

const std::string kSimYaml = ARMCTL_SOURCE_DIR "/config/sim.yaml";

Config sim_config() {
  const ConfigResult r = load_config(kSimYaml);
  EXPECT_TRUE(r.config) << (r.errors.empty() ? "" : r.errors.front());
  return *r.config;
}

std::string write_temp(const std::string& name, const std::string& text) {
  std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

// `armctl tune ARGS...` as main() runs it: the exit status, stdout and stderr.
struct TuneRun {
  int status = 0;
  std::string out, err;
};
TuneRun run_tune_command(const std::vector<std::string>& args) {
  CLI::App app("armctl");
  app.require_subcommand(1);
  const cli::Command tune = add_tune_command(app);
  std::vector<std::string> line{"tune"};
  line.insert(line.end(), args.begin(), args.end());
  TuneRun r;
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  r.status = cli::run(app, line, "armctl", [&] { return tune.run(); });
  r.out = ::testing::internal::GetCapturedStdout();
  r.err = ::testing::internal::GetCapturedStderr();
  return r;
}

// Dyadic numbers, so that theta -+ 2 sigma is exact and the expected plants can be written out;
// an arm (M-bar positive definite at every q2), or the fragment would be refused.
const char* const kDyadicFragment =
    "# armctl identify fit: a hand-made fragment\n"
    "model:\n"
    "  theta: [2, 0.25, 0.125, 1, 0.125, 0.75, 0.0625, 0.375, 1.5, 0.03125, 3, 0.25]\n"
    "identification:\n"
    "  theta_std_error: [0.0625, 0, 0.03125, 0.125, 0.03125, 0.5, 0.015625, 0.0625, 0.25, 0.03125, "
    "0.5, 0.125]\n";

TEST(TuneIdentified, FivePlantsFromAFragmentClampedAtTheFloor) {
  const IdentifiedTheta id = parse_theta_fragment(kDyadicFragment, "theta.yaml");
  const std::vector<PlantVariant> plants = identified_plants(id.theta, id.std_error, 2.0);
  ASSERT_EQ(plants.size(), 5u);
  const double f = kPlantThetaFloor;
  const std::vector<std::pair<std::string, ThetaVector>> expected{
      {"identified theta", {2, 0.25, 0.125, 1, 0.125, 0.75, 0.0625, 0.375, 1.5, 0.03125, 3, 0.25}},
      {"identified theta + 2 sigma",
       {2.125, 0.25, 0.1875, 1.25, 0.1875, 1.75, 0.09375, 0.5, 2, 0.09375, 4, 0.5}},
      {"identified theta - 2 sigma (theta_6, theta_10, theta_12 clamped at 1e-06)",
       {1.875, 0.25, 0.0625, 0.75, 0.0625, f, 0.03125, 0.25, 1, f, 2, f}},
      {"identified theta + 2 sigma inertia, - 2 sigma friction (theta_10, theta_12 clamped at "
       "1e-06)",
       {2.125, 0.25, 0.1875, 1.25, 0.1875, 1.75, 0.03125, 0.25, 1, f, 2, f}},
      {"identified theta - 2 sigma inertia, + 2 sigma friction (theta_6 clamped at 1e-06)",
       {1.875, 0.25, 0.0625, 0.75, 0.0625, f, 0.09375, 0.5, 2, 0.09375, 4, 0.5}}};
  for (std::size_t i = 0; i < plants.size(); ++i) {
    EXPECT_EQ(plants[i].label, expected[i].first) << i;
    EXPECT_EQ(plants[i].theta, expected[i].second) << plants[i].label;
  }
  // At K = 1 only theta_10 - sigma reaches 0 (not above the floor: clamped too).
  const std::vector<PlantVariant> one = identified_plants(id.theta, id.std_error, 1.0);
  EXPECT_EQ(one[1].label, "identified theta + 1 sigma");
  EXPECT_EQ(one[2].label, "identified theta - 1 sigma (theta_10 clamped at 1e-06)");
  EXPECT_EQ(one[2].theta[5], 0.25);
  EXPECT_EQ(one[2].theta[9], f);
}

TEST(TuneIdentified, ScaledPlantsAreTheMismatchPlantsAsBefore) {
  const Config base = sim_config();
  TuneOptions opt;
  opt.mismatch = 0.1;
  const std::vector<PlantVariant> plants = tune_plants(base, opt);
  ASSERT_EQ(plants.size(), 3u);
  const std::vector<double> scales = plant_scales(0.1);
  for (std::size_t s = 0; s < plants.size(); ++s) {
    EXPECT_EQ(plants[s].label, plant_label(scales[s]));
    for (std::size_t i = 0; i < 12; ++i) {
      EXPECT_EQ(plants[s].theta[i], base.plant.theta[i] * scales[s]);
    }
  }
  EXPECT_EQ(plants[2].label, "plant theta x 1.1");
  opt.mismatch = 0.0;
  ASSERT_EQ(tune_plants(base, opt).size(), 1u);
  EXPECT_EQ(tune_plants(base, opt)[0].label, "nominal plant");
}

TEST(TuneIdentified, RunTuneRanksByTheWorstOfTheFivePlants) {
  const Config base = sim_config();
  ThetaVector sigma{};
  for (std::size_t i = 0; i < sigma.size(); ++i) sigma[i] = 0.05 * base.model.theta[i];
  const GainSpace s = parse_gain_space("Ko=6|8", ControllerKind::kSyntheticVelocity, false, 1e-3);
  TuneOptions opt;
  opt.sim.duration_s = 1.0;
  opt.sim.settle_s = 0.5;
  opt.jobs = 2;
  opt.plants = identified_plants(base.model.theta, sigma, 2.0);
  const auto c = run_tune(base, s, grid_points(s), opt);
  ASSERT_EQ(c.size(), 2u);
  for (const Candidate& cand : c) {
    ASSERT_FALSE(cand.rejected) << cand.reason;
    ASSERT_EQ(cand.plants.size(), 5u);
    double worst = 0.0;
    for (const Evaluation& e : cand.plants) worst = std::max(worst, e.sim.contour_pp_m);
    EXPECT_EQ(cand.worst_pp_m, worst);
    EXPECT_EQ(cand.nominal_pp_m, cand.plants[0].sim.contour_pp_m);
  }
  // Each evaluation ran on its plant: the +2 sigma one equals a run with that plant.theta.
  Config corner = base;
  apply_gains(s, c[1].point, corner.controller);
  corner.plant.theta = opt.plants[1].theta;
  EXPECT_EQ(evaluate_offline(corner, opt.sim).sim.contour_pp_m, c[1].plants[1].sim.contour_pp_m);
  EXPECT_NE(c[1].plants[1].sim.contour_pp_m, c[1].plants[0].sim.contour_pp_m);
  const auto order = rank_candidates(c);
  EXPECT_LE(c[order[0]].worst_pp_m, c[order[1]].worst_pp_m);
}

TEST(TuneIdentified, MismatchFromIsExclusiveWithMismatchAndNeedsAFragment) {
  const std::string frag = write_temp("tune_identified_theta.yaml", kDyadicFragment);
  const std::vector<std::string> base{"--config", kSimYaml, "--grid", "Ko=8", "--quiet"};
  const auto with = [&](std::vector<std::string> more) {
    std::vector<std::string> args = base;
    args.insert(args.end(), more.begin(), more.end());
    return run_tune_command(args);
  };
  const TuneRun both = with({"--mismatch", "0.1", "--mismatch-from", frag});
  EXPECT_EQ(both.status, 2);
  EXPECT_NE(both.err.find("--mismatch-from: leave out --mismatch"), std::string::npos) << both.err;
  const TuneRun sigmas = with({"--sigmas", "3"});
  EXPECT_EQ(sigmas.status, 2);
  EXPECT_NE(sigmas.err.find("--sigmas: only with --mismatch-from"), std::string::npos)
      << sigmas.err;
  const std::string bad = write_temp("tune_identified_bad.yaml", "model:\n  theta: [1, 2]\n");
  const TuneRun refused = with({"--mismatch-from", bad});
  EXPECT_EQ(refused.status, 2);
  EXPECT_NE(refused.err.find("--mismatch-from: " + bad + ": model.theta: expected a list of 12"),
            std::string::npos)
      << refused.err;
  const TuneRun missing = with({"--mismatch-from", frag + ".absent"});
  EXPECT_EQ(missing.status, 2);
  EXPECT_NE(missing.err.find("--mismatch-from"), std::string::npos) << missing.err;
}

TEST(TuneIdentified, JsonAndFragmentNameThePlants) {
  const Config base = sim_config();
  std::string frag_text = "model:\n  theta: [";
  std::string sigma_text;
  for (std::size_t i = 0; i < 12; ++i) {
    frag_text += (i ? ", " : "") + std::to_string(base.model.theta[i]);
    sigma_text += (i ? ", " : "") + std::to_string(0.05 * base.model.theta[i]);
  }
  frag_text += "]\nidentification:\n  theta_std_error: [" + sigma_text + "]\n";
  const std::string frag = write_temp("tune_identified_sim.yaml", frag_text);
  const TuneRun r = run_tune_command({"--config", kSimYaml, "--grid", "Ko=8", "--duration", "1",
                                      "--settle", "0.5", "--mismatch-from", frag, "--sigmas", "1.5",
                                      "--json", "--quiet", "--jobs", "2"});
  ASSERT_EQ(r.status, 0) << r.err;
  const Json j = Json::parse(r.out);
  EXPECT_EQ(j["mismatch"], 0.0);
  EXPECT_EQ(j["mismatch_from"], frag);
  EXPECT_EQ(j["sigmas"], 1.5);
  EXPECT_EQ(j["runs"], 5);
  ASSERT_EQ(j["plants"].size(), 5u);
  EXPECT_EQ(j["plants"][0], "identified theta");
  EXPECT_EQ(j["plants"][2], "identified theta - 1.5 sigma");
  const std::string fragment = j["fragment"];
  EXPECT_NE(fragment.find("over 5 plant(s) (identified theta of " + frag + " -+ 1.5 sigma)"),
            std::string::npos)
      << fragment;
  EXPECT_NE(fragment.find("# plants:\n#   identified theta\n#   identified theta + 1.5 sigma\n"),
            std::string::npos)
      << fragment;

  const TuneRun m = run_tune_command({"--config", kSimYaml, "--grid", "Ko=8", "--duration", "1",
                                      "--settle", "0.5", "--mismatch", "0.1", "--json", "--quiet"});
  ASSERT_EQ(m.status, 0) << m.err;
  const Json mj = Json::parse(m.out);
  EXPECT_EQ(mj["plants"], Json::parse(R"(["nominal plant", "plant theta x 0.9",
                                            "plant theta x 1.1"])"));
  EXPECT_FALSE(mj.contains("mismatch_from"));
  const std::string mfrag = mj["fragment"];
  EXPECT_NE(mfrag.find("over 3 plant(s) (theta x {1, 0.9, 1.1}), 1 s runs"), std::string::npos)
      << mfrag;
}

}  // namespace
}  // namespace tune_identified_test
}  // namespace armctl
