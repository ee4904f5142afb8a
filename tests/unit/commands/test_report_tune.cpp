// `armctl report` and `armctl tune`: the telemetry reader and the figures of merit against
// run_offline(), the tuner's evaluation against run_offline(), the search space, deterministic
// ranking, rejection of saturating gains, and the gains fragment merged into a configuration.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "analysis/report.h"
#include "analysis/run_metrics.h"
#include "analysis/telemetry_read.h"
#include "cli/cli.h"
#include "commands/report_cmd.h"
#include "commands/tune_cmd.h"
#include "runtime/control_core.h"
#include "runtime/metrics.h"
#include "runtime/offline_sim.h"
#include "support/test_support.h"
#include "tuning/errors.h"
#include "tuning/evaluation.h"
#include "tuning/gain_space.h"
#include "tuning/gains_yaml.h"

namespace armctl {
namespace {

namespace fs = std::filesystem;

Config sim_config() {
  const ConfigResult r = load_config(ARMCTL_SOURCE_DIR "/config/sim.yaml");
  EXPECT_TRUE(r.config) << (r.errors.empty() ? "" : r.errors.front());
  return *r.config;
}

fs::path temp_file(const std::string& name) {
  return fs::temp_directory_path() / ("armctl-test-" + std::to_string(::getpid()) + "-" + name);
}

// The records of a run, produced the way run_offline() produces them.
std::vector<TickRecord> offline_records(const Config& cfg, const SimulationOptions& opt) {
  SimHal hal(sim_plant_params(cfg.plant, cfg.loop.period_s));
  ControlCore core(cfg, hal);
  core.prime();
  core.command(Command::kStart);
  std::vector<TickRecord> out;
  const auto n = static_cast<std::uint64_t>(std::llround(opt.duration_s / cfg.loop.period_s));
  TickRecord rec;
  for (std::uint64_t k = 0; k <= n; ++k) {
    core.tick(k, rec);
    out.push_back(rec);
    if (rec.state == LoopState::kFault) break;
  }
  return out;
}

// ---- report: metrics -------------------------------------------------------------------------

TEST(RunMetrics, SameDefinitionAsRunOfflineBitForBit) {
  for (const ControllerKind kind :
       {ControllerKind::kSyntheticVelocity, ControllerKind::kInverseDynamics}) {
    Config cfg = sim_config();
    cfg.controller.type = kind;
    SimulationOptions opt;
    opt.duration_s = 4.0;
    opt.settle_s = 1.5;
    const SimulationResult sim = run_offline(cfg, opt);
    RunMetricsOptions mo;
    mo.settle_s = opt.settle_s;
    const RunMetrics m = compute_run_metrics(offline_records(cfg, opt), mo);
    EXPECT_EQ(m.contour_pp_m, sim.contour_pp_m) << to_string(kind);
    EXPECT_EQ(m.contour_rms_m, sim.contour_rms_m) << to_string(kind);
    EXPECT_EQ(m.max_abs_u_settled_V, sim.max_abs_u_V) << to_string(kind);
    EXPECT_EQ(m.contour_samples, 2501u);
    EXPECT_EQ(m.rows, sim.ticks);
  }
}

TEST(RunMetrics, FromTheCsvEqualToSimulateWithinItsPrintingPrecision) {
  Config cfg = sim_config();
  SimulationOptions opt;
  opt.duration_s = 5.0;
  opt.telemetry_path = temp_file("run.csv").string();
  const SimulationResult sim = run_offline(cfg, opt);
  const Telemetry tel = read_telemetry_csv(opt.telemetry_path);
  fs::remove(opt.telemetry_path);
  EXPECT_FALSE(tel.has_timing);
  ASSERT_EQ(tel.rows.size(), sim.ticks);
  RunMetricsOptions mo;
  mo.timing_columns = tel.has_timing;
  const RunMetrics m = compute_run_metrics(tel.rows, mo);
  // ec has 9 significant digits in the CSV (|ec| < 5 mm after settling: < 2.5e-11 m each), u 6.
  EXPECT_NEAR(m.contour_pp_m, sim.contour_pp_m, 1e-10);
  EXPECT_NEAR(m.contour_rms_m, sim.contour_rms_m, 1e-10);
  EXPECT_NEAR(m.max_abs_u_settled_V, sim.max_abs_u_V, 5e-6 * sim.max_abs_u_V);
  EXPECT_TRUE(m.period_inferred);
  EXPECT_DOUBLE_EQ(m.period_s, 1e-3);
  EXPECT_EQ(m.controller, "synthetic-velocity");
  EXPECT_EQ(m.tick_step, 1u);
}

TEST(RunMetrics, InfersTheInverseDynamicsController) {
  Config cfg = sim_config();
  cfg.controller.type = ControllerKind::kInverseDynamics;
  SimulationOptions opt;
  opt.duration_s = 0.5;
  const RunMetrics m = compute_run_metrics(offline_records(cfg, opt), {});
  EXPECT_EQ(m.controller, "inverse-dynamics");
}

TEST(RunMetrics, SaturationTimingOverrunsAndGaps) {
  std::vector<TickRecord> rows;
  for (std::uint64_t k = 0; k < 10; ++k) {
    if (k == 4 || k == 5 || k == 8) continue;  // 4, 5 after an overrun row; 8 not
    TickRecord r;
    r.tick = k;
    r.t_s = static_cast<double>(k) * 1e-3;
    r.state = LoopState::kRunning;
    r.u = {k == 2 || k == 3 ? -10.0 : 1.0, k == 3 ? 10.0 - 1e-10 : 0.5};
    r.wake_latency_us = k == 3 ? 990.0f : 10.0f;
    r.exec_us = k == 3 ? 20.0f : 5.0f;
    rows.push_back(r);
  }
  RunMetricsOptions mo;
  mo.settle_s = 0.0;
  mo.timing_columns = true;
  const RunMetrics m = compute_run_metrics(rows, mo);
  EXPECT_EQ(m.saturated_rows[0], 2u);
  EXPECT_EQ(m.saturated_rows[1], 1u);
  EXPECT_EQ(m.saturated_rows_any, 2u);
  EXPECT_NEAR(m.saturated_s[0], 2e-3, 1e-15);
  EXPECT_EQ(m.overrun_rows, 1u);
  EXPECT_EQ(m.missing_ticks, 3u);
  EXPECT_EQ(m.gaps, 2u);
  EXPECT_EQ(m.missing_after_overrun, 2u);
  EXPECT_EQ(m.missing_other, 1u);
  EXPECT_EQ(m.latency_us.samples, 7u);
  EXPECT_EQ(m.latency_us.p50_us, 10.0);
  EXPECT_DOUBLE_EQ(m.latency_us.max_us, 990.0);
  EXPECT_DOUBLE_EQ(m.max_busy_us, 1010.0);
}

TEST(TelemetryRead, RejectsFilesThatAreNotTelemetry) {
  const fs::path p = temp_file("bad.csv");
  {
    std::ofstream f(p);
    f << "a,b,c\n1,2,3\n";
  }
  EXPECT_THROW((void)read_telemetry_csv(p.string()), std::runtime_error);
  {
    std::ofstream f(p);
    f << "tick,t,state,y1,y2,yd1,yd2,u1,u2,ec\n0,0,Running,1,2,3,4,5,6,x\n";
  }
  try {
    (void)read_telemetry_csv(p.string());
    ADD_FAILURE() << "a malformed number was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(":2: column ec"), std::string::npos) << e.what();
  }
  fs::remove(p);
  EXPECT_THROW((void)read_telemetry_csv("/nonexistent/run.csv"), std::runtime_error);
}

TEST(Report, SizeAndLabels) {
  int w = 0, h = 0;
  EXPECT_TRUE(parse_size("800x600", w, h));
  EXPECT_EQ(w, 800);
  EXPECT_EQ(h, 600);
  EXPECT_FALSE(parse_size("800", w, h));
  EXPECT_FALSE(parse_size("800x", w, h));
  EXPECT_FALSE(parse_size("50x50", w, h));
  EXPECT_FALSE(parse_size("800x600px", w, h));
  EXPECT_EQ(file_safe_label("sv 2000/a'b"), "sv-2000-a-b");
}

// ---- tune: evaluation ------------------------------------------------------------------------

TEST(TuneEvaluate, WholeRunPeakAndSaturationMatchTheTelemetry) {
  // evaluate_offline() is run_offline() watching every tick; its whole-run figures must equal
  // what the same run's telemetry file shows, row by row.
  for (const ControllerKind kind :
       {ControllerKind::kSyntheticVelocity, ControllerKind::kInverseDynamics}) {
    Config cfg = sim_config();
    cfg.controller.type = kind;
    cfg.limits.u_max_V << 3.0, 3.0;                // low enough that the start transient saturates
    for (double& th : cfg.plant.theta) th *= 1.1;  // a mismatched plant
    SimulationOptions opt;
    opt.duration_s = 3.0;
    const Evaluation ev = evaluate_offline(cfg, opt);
    opt.telemetry_path = ::testing::TempDir() + "tune_eval.csv";
    const SimulationResult res = run_offline(cfg, opt);
    EXPECT_EQ(res.contour_pp_m, ev.sim.contour_pp_m);
    EXPECT_EQ(res.ticks, ev.sim.ticks);
    std::ifstream csv(opt.telemetry_path);
    std::string line;
    std::getline(csv, line);  // the header: find u1 (u2 follows it)
    int u1_column = -1;
    {
      std::stringstream header(line);
      std::string name;
      for (int c = 0; std::getline(header, name, ','); ++c)
        if (name == "u1") u1_column = c;
    }
    ASSERT_GE(u1_column, 0) << line;
    std::array<double, 2> peak{0.0, 0.0};
    std::array<std::uint64_t, 2> saturated{0, 0};
    while (std::getline(csv, line)) {
      std::stringstream row(line);
      std::string cell;
      for (int c = 0; std::getline(row, cell, ','); ++c) {
        if (c == u1_column || c == u1_column + 1) {
          const double u = std::abs(std::stod(cell));
          const std::size_t j = static_cast<std::size_t>(c - u1_column);
          peak[j] = std::max(peak[j], u);
          if (u >= 3.0 - 1e-9) ++saturated[j];
        }
      }
    }
    for (std::size_t j = 0; j < 2; ++j) {
      EXPECT_NEAR(ev.peak_abs_u_V[j], peak[j], 1e-5 * peak[j]);  // the CSV prints 6 digits
      EXPECT_EQ(ev.saturated_ticks[j], saturated[j]);
    }
    EXPECT_GT(saturated[0] + saturated[1], 0u) << "the transient must reach the 3 V limit";
    EXPECT_GE(std::max(ev.peak_abs_u_V[0], ev.peak_abs_u_V[1]), ev.sim.max_abs_u_V);
  }
}

// ---- tune: search space ----------------------------------------------------------------------

TEST(TuneGrid, ParsesRangesListsAndSingleValues) {
  const GainSpace s = parse_gain_space("Ko=4:16:4, Ki1=2|5 ,A=500",
                                       ControllerKind::kSyntheticVelocity, false, 1e-3);
  ASSERT_EQ(s.axes.size(), 3u);
  EXPECT_EQ(s.axes[0].values, (std::vector<double>{4, 8, 12, 16}));
  EXPECT_EQ(s.axes[0].joint, -1);
  EXPECT_EQ(s.axes[1].key, "Ki");
  EXPECT_EQ(s.axes[1].joint, 0);
  EXPECT_EQ(s.axes[1].values, (std::vector<double>{2, 5}));
  EXPECT_EQ(s.axes[2].values, (std::vector<double>{500}));
  const auto points = grid_points(s);
  ASSERT_EQ(points.size(), 8u);
  EXPECT_EQ(points[0], (std::vector<double>{4, 2, 500}));
  EXPECT_EQ(points[1], (std::vector<double>{4, 5, 500}));  // the last axis changes fastest
  EXPECT_EQ(points[7], (std::vector<double>{16, 5, 500}));

  ControllerConfig c;
  apply_gains(s, points[1], c);
  EXPECT_EQ(c.synthetic_velocity.ko, Vec2(4, 4));
  EXPECT_EQ(c.synthetic_velocity.ki, Vec2(5, 8));  // joint 2 keeps its value
  EXPECT_EQ(c.synthetic_velocity.a, Vec2(500, 500));
}

TEST(TuneGrid, RejectsMistakesNamingTheItem) {
  const auto error = [](const std::string& spec, ControllerKind k, bool lhs) {
    try {
      (void)parse_gain_space(spec, k, lhs, 1e-3);
    } catch (const TuneError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const auto sv = ControllerKind::kSyntheticVelocity;
  EXPECT_NE(error("Kv=1:2:1", sv, false).find("not a gain of synthetic-velocity"),
            std::string::npos);
  EXPECT_NE(error("Ki=1", ControllerKind::kInverseDynamics, false).find("Kp (or Kp1/Kp2), Kv"),
            std::string::npos);
  EXPECT_EQ(error("Kp=1:2:1,Kv=1", ControllerKind::kInverseDynamics, false), "accepted");
  EXPECT_NE(error("Ko=4,Ko1=5", sv, false).find("set twice"), std::string::npos);
  EXPECT_NE(error("A=1000:2500:500", sv, false).find("A T < 2"), std::string::npos);
  EXPECT_NE(error("Ko=4:16:0", sv, false).find("step must be positive"), std::string::npos);
  EXPECT_NE(error("Ko=4:16", sv, false).find("needs --samples"), std::string::npos);
  EXPECT_NE(error("Ko=4:16:4", sv, true).find("range lo:hi"), std::string::npos);
  EXPECT_NE(error("Ko=-1|2", sv, false).find("positive"), std::string::npos);
  EXPECT_NE(error("Ko=x", sv, false).find("not a number"), std::string::npos);
  EXPECT_NE(error("Ko", sv, false).find("expected NAME="), std::string::npos);
}

TEST(TuneGrid, LatinHypercubeIsDeterministicAndStratified) {
  const GainSpace s =
      parse_gain_space("Ko=4:16,Ki=2:16,Kp=0.8", ControllerKind::kSyntheticVelocity, true, 1e-3);
  const auto a = latin_hypercube(s, 20, 7);
  EXPECT_EQ(a, latin_hypercube(s, 20, 7));
  EXPECT_NE(a, latin_hypercube(s, 20, 8));
  for (std::size_t d = 0; d < 2; ++d) {
    const double lo = s.axes[d].lo, hi = s.axes[d].hi;
    std::vector<int> strata(20, 0);
    for (const auto& p : a) {
      ASSERT_GE(p[d], lo);
      ASSERT_LE(p[d], hi);
      ++strata[std::min(19, static_cast<int>((p[d] - lo) / (hi - lo) * 20.0))];
    }
    // One point per stratum (rounding to 4 digits may move a point across a boundary only if
    // it lies within 1e-3 relative of it; not at this seed).
    for (const int n : strata) EXPECT_EQ(n, 1);
  }
  for (const auto& p : a) EXPECT_EQ(p[2], 0.8);
}

// ---- tune: ranking ---------------------------------------------------------------------------

TEST(Tune, DeterministicRankingWhateverTheThreadCount) {
  const Config base = sim_config();
  // Ko = 6 twice: equal results, so the tie must go to grid order.
  const GainSpace s =
      parse_gain_space("Ko=6|4|6,Ki=8|12", ControllerKind::kSyntheticVelocity, false, 1e-3);
  const auto points = grid_points(s);
  TuneOptions opt;
  opt.sim.duration_s = 3.0;
  opt.sim.settle_s = 1.0;
  opt.jobs = 1;
  const auto one = run_tune(base, s, points, opt);
  opt.jobs = 3;
  std::size_t calls = 0;
  const auto three = run_tune(base, s, points, opt, [&](std::size_t, std::size_t) { ++calls; });
  EXPECT_GT(calls, 0u);
  const auto r1 = rank_candidates(one), r3 = rank_candidates(three);
  EXPECT_EQ(r1, r3);
  ASSERT_EQ(one.size(), 6u);
  for (std::size_t i = 0; i < one.size(); ++i) {
    EXPECT_EQ(one[i].worst_pp_m, three[i].worst_pp_m);
    EXPECT_FALSE(one[i].rejected) << one[i].reason;
  }
  EXPECT_EQ(one[0].worst_pp_m, one[4].worst_pp_m);  // (6, 8) at 0 and at 4
  const auto pos = [&](std::size_t idx) {
    return std::find(r1.begin(), r1.end(), idx) - r1.begin();
  };
  EXPECT_LT(pos(0), pos(4));
  EXPECT_EQ(pos(0) + 1, pos(4));
  for (std::size_t k = 1; k < r1.size(); ++k) {
    EXPECT_LE(one[r1[k - 1]].worst_pp_m, one[r1[k]].worst_pp_m);
  }
}

TEST(Tune, RejectsGainsThatSaturateTheDacWithTheReason) {
  const Config base = sim_config();
  // Ko = 12: |u1| hits 10 V in the start transient (the settled max |u| is far below it);
  // Ko = 30 also leaves the workspace.
  const GainSpace s =
      parse_gain_space("Ko=8|12|30", ControllerKind::kSyntheticVelocity, false, 1e-3);
  TuneOptions opt;
  opt.sim.duration_s = 2.5;
  opt.jobs = 2;
  const auto c = run_tune(base, s, grid_points(s), opt);
  ASSERT_EQ(c.size(), 3u);
  EXPECT_FALSE(c[0].rejected) << c[0].reason;
  EXPECT_TRUE(c[1].rejected);
  EXPECT_NE(c[1].reason.find("saturates the D/A on the nominal plant"), std::string::npos)
      << c[1].reason;
  EXPECT_NE(c[1].reason.find(">= limit 10 V"), std::string::npos) << c[1].reason;
  EXPECT_LT(c[1].plants[0].sim.max_abs_u_V, 10.0) << "saturates only before the settle time";
  EXPECT_TRUE(std::isnan(c[1].worst_pp_m));
  EXPECT_TRUE(c[2].rejected);
  EXPECT_NE(c[2].reason.find("faults on the nominal plant: workspace"), std::string::npos)
      << c[2].reason;
  const auto order = rank_candidates(c);
  EXPECT_EQ(order, (std::vector<std::size_t>{0, 1, 2}));
}

TEST(Tune, MismatchEvaluatesThreePlantsAndRanksByTheWorst) {
  const Config base = sim_config();
  const GainSpace s = parse_gain_space("Ko=8", ControllerKind::kSyntheticVelocity, false, 1e-3);
  TuneOptions opt;
  opt.sim.duration_s = 3.0;
  opt.mismatch = 0.1;
  opt.jobs = 2;
  const auto c = run_tune(base, s, grid_points(s), opt);
  ASSERT_EQ(c.size(), 1u);
  ASSERT_EQ(c[0].plants.size(), 3u);
  EXPECT_EQ(plant_scales(0.1), (std::vector<double>{1.0, 0.9, 1.1}));
  double worst = 0.0;
  for (const Evaluation& e : c[0].plants) worst = std::max(worst, e.sim.contour_pp_m);
  EXPECT_EQ(c[0].worst_pp_m, worst);
  EXPECT_EQ(c[0].nominal_pp_m, c[0].plants[0].sim.contour_pp_m);
  EXPECT_NE(c[0].plants[1].sim.contour_pp_m, c[0].plants[0].sim.contour_pp_m);
}

// ---- tune: fragment and merge ----------------------------------------------------------------

TEST(TuneFragment, MergesIntoTheBenchConfigKeepingItsComments) {
  ControllerConfig c;
  c.synthetic_velocity.kp = Vec2(0.9, 0.7);
  c.synthetic_velocity.ki = Vec2(10.0, 12.5);
  c.synthetic_velocity.ko = Vec2(7.123456789, 5.0);
  const std::string frag =
      gains_fragment(ControllerKind::kSyntheticVelocity, c, "a comment\nsecond line");
  EXPECT_EQ(frag.rfind("# a comment\n# second line\ncontroller:\n  synthetic_velocity:\n", 0), 0u)
      << frag;
  const auto gains = parse_fragment(frag, "frag");
  ASSERT_EQ(gains.size(), 4u);
  const std::string text = test::file_text(ARMCTL_SOURCE_DIR "/config/sim.yaml");
  const std::string merged = merge_gains(text, gains, "merged.yaml");
  const ConfigResult r = parse_config(merged, "merged.yaml");
  ASSERT_TRUE(r.config) << r.errors.front();
  EXPECT_EQ(r.config->controller.synthetic_velocity.kp, c.synthetic_velocity.kp);
  EXPECT_EQ(r.config->controller.synthetic_velocity.ki, c.synthetic_velocity.ki);
  EXPECT_EQ(r.config->controller.synthetic_velocity.ko, c.synthetic_velocity.ko);
  EXPECT_EQ(r.config->controller.inverse_dynamics.kp, Vec2(100, 100));  // untouched
  EXPECT_NE(merged.find("# Kp' [V s/rad]"), std::string::npos) << "comments must survive";
  EXPECT_NE(merged.find("# armctl bench configuration"), std::string::npos);
  // Only the four gain lines differ.
  std::istringstream a(text), b(merged);
  std::string la, lb;
  int differ = 0, lines = 0;
  while (std::getline(a, la) && std::getline(b, lb)) {
    ++lines;
    if (la != lb) ++differ;
  }
  EXPECT_EQ(differ, 4);
  EXPECT_GT(lines, 50);
}

TEST(TuneFragment, MergesBlockSequencesAndMissingSections) {
  const std::vector<GainEntry> gains{{"inverse_dynamics", "Kp", Vec2(50, 60)},
                                     {"inverse_dynamics", "Kv", Vec2(10, 11)}};
  // Block-style value, then a section the file does not have.
  const std::string base = test::file_text(ARMCTL_SOURCE_DIR "/config/sim.yaml");
  std::string block = base;
  const std::string flow = "    Kp: [100.0, 100.0]       # Kp' [1/s^2]";
  ASSERT_NE(block.find(flow), std::string::npos);
  block.replace(block.find(flow), flow.size(), "    Kp:\n      - 100.0\n      - 100.0");
  ASSERT_TRUE(parse_config(block, "block.yaml").config);
  const ConfigResult r = parse_config(merge_gains(block, gains, "m.yaml"), "m.yaml");
  ASSERT_TRUE(r.config) << r.errors.front();
  EXPECT_EQ(r.config->controller.inverse_dynamics.kp, Vec2(50, 60));
  EXPECT_EQ(r.config->controller.inverse_dynamics.kv, Vec2(10, 11));

  // Without an inverse_dynamics section at all.
  std::string none = base;
  const auto from = none.find("  inverse_dynamics:");
  const auto to = none.find("trajectory:");
  ASSERT_NE(from, std::string::npos);
  none.erase(from, to - from);
  ASSERT_TRUE(parse_config(none, "none.yaml").config);
  const ConfigResult n = parse_config(merge_gains(none, gains, "n.yaml"), "n.yaml");
  ASSERT_TRUE(n.config) << n.errors.front();
  EXPECT_EQ(n.config->controller.inverse_dynamics.kp, Vec2(50, 60));

  // A flow-style controller section falls back to a YAML round trip.
  const std::string flow_cfg =
      "controller: {type: inverse-dynamics, inverse_dynamics: {Kp: [1, 2]}}\n";
  const ConfigResult f = parse_config(merge_gains(flow_cfg, gains, "f.yaml"), "f.yaml");
  ASSERT_TRUE(f.config) << f.errors.front();
  EXPECT_EQ(f.config->controller.inverse_dynamics.kv, Vec2(10, 11));
}

TEST(TuneFragment, RejectsWhatIsNotAGainsFragment) {
  EXPECT_THROW((void)parse_fragment("loop: {period_s: 0.001}\n", "f"), TuneError);
  EXPECT_THROW((void)parse_fragment("controller:\n  type: inverse-dynamics\n", "f"), TuneError);
  EXPECT_THROW((void)parse_fragment("controller:\n  synthetic_velocity:\n    Kv: [1, 2]\n", "f"),
               TuneError);
  EXPECT_THROW((void)parse_fragment("controller:\n  synthetic_velocity:\n    Kp: [1]\n", "f"),
               TuneError);
  EXPECT_THROW((void)parse_fragment("[", "f"), TuneError);
  // A merged gain the loader refuses (A T >= 2) is refused with the loader's message.
  const std::string text = test::file_text(ARMCTL_SOURCE_DIR "/config/sim.yaml");
  try {
    (void)merge_gains(text, {{"synthetic_velocity", "A", Vec2(3000, 500)}}, "bad.yaml");
    ADD_FAILURE() << "an invalid merge was accepted";
  } catch (const TuneError& e) {
    EXPECT_NE(std::string(e.what()).find("controller.synthetic_velocity.A"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace armctl
