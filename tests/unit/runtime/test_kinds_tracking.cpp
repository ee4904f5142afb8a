// Every example trajectory of config/trajectories/, run as `armctl start --trajectory FILE`
// runs it (the shipped bench configuration with that file's trajectory section), tracked by the
// synthetic-velocity controller on the simulated rig at 2000 counts/rev from a smooth approach:
// no fault, and the contouring and tracking errors after the 2 s settle time within bounds.
//
// The bounds: each is the figure of the run recorded beside it (armctl simulate --config
// FILE --duration D, the same run) times 1.5, rounded up to the next 0.05 mm. The simulation is
// deterministic, so a run only moves off its figure if the code changes; 1.5x leaves room for a
// change that does not matter (an ulp in a spline) and catches one that does (a wrong
// derivative or a lost feedforward shows as several times the error).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <optional>
#include <string>

#include "config/config.h"
#include "runtime/offline_sim.h"
#include "support/test_support.h"

namespace armctl {
namespace kinds_tracking_test {

struct KindCase {
  const char* file;  // in config/trajectories/; "" = the configuration's own circle
  double duration_s;
  double contour_pp_mm, contour_rms_mm, track_max_mm, track_rms_mm;  // bounds
};

// The bench configuration with the case's trajectory, approached smoothly; nullopt (and the
// errors reported) if it does not load.
std::optional<Config> case_config(const KindCase& k) {
  const std::string sim = test::source_path("config/sim.yaml");
  ConfigResult r;
  if (*k.file == '\0') {
    r = load_config(sim);
  } else {
    const std::string path = test::source_path(std::string("config/trajectories/") + k.file);
    const TrajectoryOverride t{path, test::file_text(path)};
    r = parse_config(test::file_text(sim), sim, {}, &t);
  }
  EXPECT_TRUE(r.config) << (r.errors.empty() ? "" : r.errors.front());
  if (!r.config) return std::nullopt;
  Config c = *r.config;
  c.run.approach = ApproachMode::kSmooth;
  return c;
}

class KindsTracking : public ::testing::TestWithParam<KindCase> {};

TEST_P(KindsTracking, TrackedWithinTheBoundsOfItsRecordedRun) {
  const KindCase& k = GetParam();
  const std::optional<Config> loaded = case_config(k);
  ASSERT_TRUE(loaded) << k.file << " does not load";
  const Config& c = *loaded;
  ASSERT_EQ(c.plant.counts_per_rev, 2000);
  SimulationOptions opt;
  opt.duration_s = k.duration_s;
  opt.settle_s = 2.0;
  const SimulationResult r = run_offline(c, opt);
  ASSERT_EQ(r.start_refusal, std::nullopt);
  ASSERT_EQ(r.fault, FaultCode::kNone) << "at t = " << r.fault_t_s;
  ASSERT_FALSE(std::isnan(r.contour_pp_m)) << "no tick after the settle time";
  std::printf("[ figures  ] %-20s contour p-p %.3f rms %.3f mm, tracking max %.3f rms %.3f mm\n",
              *k.file ? k.file : "circle (sim.yaml)", r.contour_pp_m * 1e3, r.contour_rms_m * 1e3,
              r.track_max_m * 1e3, r.track_rms_m * 1e3);
  EXPECT_LE(r.contour_pp_m * 1e3, k.contour_pp_mm);
  EXPECT_LE(r.contour_rms_m * 1e3, k.contour_rms_mm);
  EXPECT_LE(r.track_max_m * 1e3, k.track_max_mm);
  EXPECT_LE(r.track_rms_m * 1e3, k.track_rms_mm);
  // Tracking is the stricter measure: a point on the path at the wrong time is no contouring
  // error but is a tracking error.
  EXPECT_GE(r.track_rms_m, r.contour_rms_m * 0.99);
}

// Recorded figures [mm]: contour p-p, rms; tracking max, rms (this test prints them):
//   circle (sim.yaml)   0.886 0.151  0.591 0.216    lemniscate      0.447 0.130  0.488 0.187
//   waypoints           0.712 0.143  0.713 0.213    spline          0.354 0.121  0.443 0.188
//   file (ellipse.csv)  0.448 0.147  0.687 0.207    joint_fourier   0.420 0.078  0.690 0.209
INSTANTIATE_TEST_SUITE_P(
    ExampleTrajectories, KindsTracking,
    ::testing::Values(KindCase{"", 14.0, 1.35, 0.25, 0.90, 0.35},
                      KindCase{"lemniscate.yaml", 14.0, 0.70, 0.20, 0.75, 0.30},
                      KindCase{"waypoints.yaml", 14.0, 1.10, 0.25, 1.10, 0.35},
                      KindCase{"spline.yaml", 14.0, 0.55, 0.20, 0.70, 0.30},
                      KindCase{"file.yaml", 12.0, 0.70, 0.25, 1.05, 0.35},
                      KindCase{"joint_fourier.yaml", 14.0, 0.65, 0.15, 1.05, 0.35}),
    [](const ::testing::TestParamInfo<KindCase>& info) {
      std::string name = *info.param.file ? info.param.file : "circle";
      return name.substr(0, name.find('.'));
    });

}  // namespace kinds_tracking_test
}  // namespace armctl
