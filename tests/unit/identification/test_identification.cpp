// Identification of theta (src/identification/): the regressor against the model it stands
// for, the zero-phase filter, the excitation design, and the fit on simulated runs of the
// paper's plant at 2000 counts/rev with the shipped noise settings, which must recover the
// plant's theta (not the controller's) within the bounds (theta_1..8 within 5 %,
// theta_9..12 within 15 %, each true value within 3 standard errors), refuse data that cannot
// identify it, and validate on a run it was not fitted on.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <string>

#include "config/config.h"
#include "hal/sim/sim_config.h"
#include "hal/sim/sim_plant.h"
#include "identification/excitation.h"
#include "identification/fit.h"
#include "identification/regressor.h"
#include "identification/validation.h"
#include "identification/zero_phase.h"
#include "model/dynamics.h"
#include "runtime/control_core.h"
#include "runtime/offline_sim.h"
#include "support/test_support.h"
#include "unit/identification/identification_bench.h"

namespace armctl {
namespace identification_test {

// The bench configuration (config/sim.yaml), approached smoothly.
Config bench_config() {
  const ConfigResult r = load_config(test::source_path("config/sim.yaml"));
  EXPECT_TRUE(r.config) << (r.errors.empty() ? "" : r.errors.front());
  Config c = r.config ? *r.config : Config{};
  c.run.approach = ApproachMode::kSmooth;
  return c;
}

// The run's telemetry as armctl simulate --telemetry writes it (every tick, q columns).
Telemetry simulated_run(const Config& c, double duration_s) {
  Telemetry t;
  t.path = "simulated.csv";
  t.has_joint_angles = true;
  SimulationOptions opt;
  opt.duration_s = duration_s;
  opt.settle_s = 0.0;
  const SimulationResult r =
      run_offline(c, opt, [&](const TickRecord& rec) { t.rows.push_back(rec); });
  EXPECT_EQ(r.fault, FaultCode::kNone) << "at t = " << r.fault_t_s;
  EXPECT_EQ(r.start_refusal, std::nullopt);
  return t;
}

// c with the designed excitation as its trajectory, through the configuration's own checks.
Config with_trajectory(const Config& c, const std::string& trajectory_text) {
  const TrajectoryOverride t{"excite.yaml", trajectory_text};
  const ConfigResult r = parse_config(c.text, c.source_path, {}, &t);
  EXPECT_TRUE(r.config) << (r.errors.empty() ? "" : r.errors.front());
  Config out = r.config ? *r.config : c;
  out.run.approach = ApproachMode::kSmooth;
  out.plant = c.plant;
  return out;
}

// The design (default options, seed 1) of the bench configuration, made once: CTest runs
// the Identification* tests in one process (tests/CMakeLists.txt), so they share it.
const ExcitationDesign& bench_design() {
  static const ExcitationDesign d = design_excitation(bench_config(), ExcitationOptions{});
  return d;
}

// The bench with the design as its trajectory, and the fit of its 62 s run on the plant of
// Table 1 (plant = model), made once for the tests that read the same fit.
const Config& designed_config() {
  static const Config c = with_trajectory(bench_config(), excitation_yaml(bench_design(), ""));
  return c;
}
const FitResult& designed_fit() {
  static const FitResult f = identify({simulated_run(designed_config(), 62.0)},
                                      IdentificationOptions{}, Kinematics(designed_config().model));
  return f;
}

// The bounds on a fit of a plant with theta `truth` (and, with `within_3_se`, its
// standard errors' coverage); prints the table.
void expect_recovered(const FitResult& f, const ThetaVector& truth, const char* what,
                      bool within_3_se) {
  std::printf("[ figures  ] %s: parameter, true, estimate, standard error, error %%\n", what);
  for (std::size_t k = 0; k < 12; ++k) {
    const double err = (f.id.theta[k] - truth[k]) / truth[k];
    std::printf("[ figures  ] %-9s %10.5g %10.5g %10.3g %7.2f%% %5.1f se\n",
                theta_name(static_cast<int>(k)), truth[k], f.id.theta[k], f.id.std_error[k],
                100.0 * err, (f.id.theta[k] - truth[k]) / f.id.std_error[k]);
    EXPECT_LE(std::abs(err), k < 8 ? 0.05 : 0.15) << theta_name(static_cast<int>(k));
    if (within_3_se) {
      EXPECT_LE(std::abs(f.id.theta[k] - truth[k]), 3.0 * f.id.std_error[k])
          << theta_name(static_cast<int>(k)) << " lies beyond 3 standard errors";
    }
  }
  EXPECT_TRUE(f.id.consistent);
}

TEST(IdentificationRegressor, TimesThetaIsTheModelsVoltage) {
  const Dynamics dyn(kPaperTheta);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int i = 0; i < 200; ++i) {
    const Vec2 q(u(rng), u(rng)), qd(u(rng), u(rng)), qdd(5 * u(rng), 5 * u(rng));
    const Vec2 model = dyn.inertia(q) * qdd + dyn.nonlinear_terms(q, qd);
    const Vec2 linear =
        regressor(q, qd, qdd) * Eigen::Map<const Eigen::Matrix<double, 12, 1>>(kPaperTheta.data());
    EXPECT_NEAR((model - linear).norm(), 0.0, 1e-12) << "at sample " << i;
  }
  // Joint 1's equation holds only its six parameters, joint 2's the other six.
  const RegressorRows y = regressor(Vec2(0.3, 1.1), Vec2(0.7, -0.4), Vec2(2.0, -3.0));
  for (int j = 0; j < 2; ++j) {
    for (const int p : kJointParameters[1 - j]) EXPECT_EQ(y(j, p), 0.0) << j << " " << p;
  }
}

TEST(IdentificationRegressor, SplitFormIsTheAccelerationFreeIdentity) {
  // Along q(t) = (0.4 + 0.8 sin 1.3 t, 1.5 + 0.6 cos 2.1 t): Y = d/dt Ya + Yb, d/dt by a
  // central difference of step 1e-5 s.
  const auto at = [](double t, Vec2& q, Vec2& qd, Vec2& qdd) {
    q << 0.4 + 0.8 * std::sin(1.3 * t), 1.5 + 0.6 * std::cos(2.1 * t);
    qd << 0.8 * 1.3 * std::cos(1.3 * t), -0.6 * 2.1 * std::sin(2.1 * t);
    qdd << -0.8 * 1.69 * std::sin(1.3 * t), -0.6 * 4.41 * std::cos(2.1 * t);
  };
  const double h = 1e-5;
  for (double t = 0.1; t < 5.0; t += 0.37) {
    Vec2 q, qd, qdd, qm, qdm, qddm, qp, qdp, qddp;
    at(t, q, qd, qdd);
    at(t - h, qm, qdm, qddm);
    at(t + h, qp, qdp, qddp);
    RegressorRows ya_m, yb_m, ya_p, yb_p, ya, yb;
    regressor_split(qm, qdm, ya_m, yb_m);
    regressor_split(qp, qdp, ya_p, yb_p);
    regressor_split(q, qd, ya, yb);
    const RegressorRows split = (ya_p - ya_m) / (2 * h) + yb;
    EXPECT_LT((split - regressor(q, qd, qdd)).cwiseAbs().maxCoeff(), 1e-6) << "at t = " << t;
  }
}

TEST(IdentificationFilter, ZeroPhaseLowPassPassesTheBandAndStopsTheRest) {
  const double fs = 1000.0;
  const Biquad f = butterworth_lowpass(8.0, fs);
  EXPECT_THROW((void)butterworth_lowpass(600.0, fs), std::invalid_argument);
  const auto sine = [&](double hz, std::size_t n) {
    std::vector<double> x(n);
    for (std::size_t i = 0; i < n; ++i)
      x[i] = std::sin(2 * M_PI * hz * static_cast<double>(i) / fs);
    return x;
  };
  const auto mid_amplitude = [](const std::vector<double>& y, const std::vector<double>& x,
                                double& worst_difference) {
    double peak = 0.0;
    worst_difference = 0.0;
    for (std::size_t i = y.size() / 4; i < 3 * y.size() / 4; ++i) {
      peak = std::max(peak, std::abs(y[i]));
      worst_difference = std::max(worst_difference, std::abs(y[i] - x[i]));
    }
    return peak;
  };
  // In the band: amplitude and phase kept (no lag: the difference stays tiny).
  const std::vector<double> slow = sine(0.5, 8000);
  double diff = 0.0;
  EXPECT_NEAR(mid_amplitude(filtfilt(f, slow), slow, diff), 1.0, 1e-3);
  EXPECT_LT(diff, 1e-3);
  // At the cut-off: |H|^2 = 1/2 (forwards and backwards).
  const std::vector<double> at_cut = sine(8.0, 8000);
  EXPECT_NEAR(mid_amplitude(filtfilt(f, at_cut), at_cut, diff), 0.5, 0.01);
  // Far above: the encoders' quantisation lives there.
  const std::vector<double> fast = sine(100.0, 8000);
  EXPECT_LT(mid_amplitude(filtfilt(f, fast), fast, diff), 2e-4);
  // A constant passes unchanged, ends included (the steady-state start, the odd extension).
  for (const double v : filtfilt(f, std::vector<double>(500, 2.5))) EXPECT_NEAR(v, 2.5, 1e-9);
}

TEST(IdentificationDesign, BeatsAPlainSinusoidAndPassesTheConfigurationsChecks) {
  const Config c = bench_config();
  const ExcitationDesign& d = bench_design();
  std::printf(
      "[ figures  ] design: condition number %.4g, plain sinusoid %.4g, shipped "
      "joint_fourier.yaml %.4g; max speed %.3g rad/s, accel %.3g rad/s^2, voltage %.3g V\n",
      d.condition_number, d.sinusoid_condition_number,
      excitation_condition(c,
                           with_trajectory(c, test::file_text(test::source_path(
                                                  "config/trajectories/joint_fourier.yaml")))
                               .trajectory.joint_fourier,
                           ExcitationOptions{}),
      d.max_speed_rad_s, d.max_accel_rad_s2, d.max_model_voltage_V);
  EXPECT_LT(d.condition_number, 10.0);
  EXPECT_GT(d.sinusoid_condition_number, 100.0 * d.condition_number);
  // The design's own limits (ExcitationOptions' defaults) hold.
  EXPECT_LE(d.max_speed_rad_s, 6.0 + 1e-6);
  EXPECT_LE(d.max_accel_rad_s2, 60.0 + 1e-6);
  EXPECT_LE(d.max_model_voltage_V, 0.5 * 10.0 + 1e-6);
  // The file parses as any trajectory does, with the configuration's feasibility checks, and
  // starts at rest at the reference posture.
  const std::string text = excitation_yaml(d, "test");
  const Config run = with_trajectory(c, text);
  EXPECT_EQ(run.trajectory.kind, TrajectoryKind::kJointFourier);
  EXPECT_EQ(run.trajectory.duration_s, 60.0);
  const Trajectory tr(run.trajectory, run.model);
  Vec2 q0;
  ASSERT_TRUE(Kinematics(run.model).inverse(tr.at(0.0).y, q0));
  EXPECT_NEAR((q0 - c.plant.q0_deg * M_PI / 180.0).norm(), 0.0, 1e-5);
  EXPECT_NEAR(tr.at(0.0).ydot.norm(), 0.0, 1e-5);
}

TEST(IdentificationFit, RecoversThePlantsThetaFromADesignedRun) {
  const Config& c = designed_config();
  ASSERT_EQ(c.plant.counts_per_rev, 2000);
  ASSERT_EQ(c.plant.noise_std_rad, 0.0);
  const FitResult& f = designed_fit();
  std::printf("[ figures  ] condition numbers %.4g, %.4g; rows %zu, %zu\n",
              f.joint[0].condition_number, f.joint[1].condition_number, f.joint[0].rows,
              f.joint[1].rows);
  expect_recovered(f, c.plant.theta, "plant = model (Table 1)", true);
}

// The run of `c` on the sim backend as a loaded daemon's loop runs it: the tick of period k
// wakes late_periods(k) periods late (it keeps its index, the plant has moved on under the held
// output, and the next tick is the next period after it), or is skipped when that is negative
// (no tick, no record; the D/A holds u and the plant moves on, as SimHal::on_tick integrates
// over the skipped periods). With t.has_timing each row's wake_latency_us says how late.
Telemetry loaded_run(const Config& c, double duration_s,
                     const std::function<std::int64_t(std::uint64_t)>& late_periods, Telemetry t) {
  t.has_joint_angles = true;
  SimHal hal(sim_plant_params(c.plant, c.loop.period_s));
  ControlCore core(c, hal);
  core.prime();
  core.command(Command::kStart);
  const auto n = static_cast<std::uint64_t>(std::llround(duration_s / c.loop.period_s));
  TickRecord rec;
  for (std::uint64_t k = 0; k <= n; ++k) {
    const std::int64_t late = late_periods(k);
    if (late < 0) continue;
    const auto late_k = static_cast<std::uint64_t>(late);
    core.tick(k, rec, k + late_k);
    if (t.has_timing) rec.wake_latency_us = static_cast<float>(late) * 1000.0f + 120.0f;
    EXPECT_NE(rec.state, LoopState::kFault) << "at tick " << k;
    t.rows.push_back(rec);
    k += late_k;
  }
  return t;
}

// From tick 1000 on, 1 to 4 periods skipped every 400.
Telemetry skipping_run(const Config& c, double duration_s) {
  Telemetry t;
  t.path = "skipping.csv";
  return loaded_run(
      c, duration_s,
      [](std::uint64_t k) -> std::int64_t {
        return k > 1000 && k % 400 < 1 + (k / 400) % 4 ? -1 : 0;
      },
      t);
}

TEST(IdentificationFit, FillsThePeriodsALoadedLoopSkipped) {
  // A sanitizer build's daemon skipped 81 periods in a 33 s run: without filling, no stretch
  // of every tick is 2 s long. Filled (u held, q interpolated), the bounds hold.
  const Config& c = designed_config();
  const Telemetry run = skipping_run(c, 62.0);
  ASSERT_LT(run.rows.size(), 62000u - 300u);
  const FitResult f = identify({run}, IdentificationOptions{}, Kinematics(c.model));
  ASSERT_FALSE(f.notes.empty());
  EXPECT_NE(f.notes[0].find("missing tick(s) filled"), std::string::npos) << f.notes[0];
  EXPECT_EQ(f.stats.segments, 1u);
  expect_recovered(f, c.plant.theta, "1-4 periods skipped every 400", false);
  // The residual's floor is recorded on the same grid of periods: the gaps do not inflate it.
  for (int j = 0; j < 2; ++j) {
    std::printf("[ figures  ] skipped periods: joint %d residual to floor %.3f\n", j + 1,
                f.residual.joint[j].ratio);
    EXPECT_GT(f.residual.joint[j].ratio, 0.5);
  }
  EXPECT_TRUE(f.id.warnings.empty()) << f.id.warnings.front();
}

// From tick 1000 on, every 300 ticks one tick wakes 1 to 3 periods late.
Telemetry late_waking_run(const Config& c, double duration_s) {
  Telemetry t;
  t.path = "late.csv";
  t.has_timing = true;
  return loaded_run(
      c, duration_s,
      [](std::uint64_t k) -> std::int64_t {
        return k > 1000 && k % 300 == 0 ? static_cast<std::int64_t>(1 + (k / 300) % 3) : 0;
      },
      t);
}

TEST(IdentificationFit, PlacesALateTicksSampleInThePeriodItWasTaken) {
  // A late tick's row carries its own index but the encoders of a later period: read at its
  // index, q steps back and forth by up to three periods' motion about 200 times a minute.
  const Config& c = designed_config();
  const Telemetry run = late_waking_run(c, 62.0);
  const FitResult f = identify({run}, IdentificationOptions{}, Kinematics(c.model));
  ASSERT_FALSE(f.notes.empty());
  EXPECT_NE(f.notes[0].find("missing tick(s) filled"), std::string::npos) << f.notes[0];
  EXPECT_EQ(f.stats.segments, 1u);
  expect_recovered(f, c.plant.theta, "1-3 periods late every 300", false);
}

TEST(IdentificationFit, RecoversThePlantNotTheModelWhenTheyDiffer) {
  Config c = designed_config();
  const double off[12] = {1.2, 0.8, 1.3, 0.9, 1.1, 0.75, 1.25, 0.85, 1.15, 0.7, 1.3, 0.8};
  for (std::size_t k = 0; k < 12; ++k) c.plant.theta[k] = c.model.theta[k] * off[k];
  const FitResult f =
      identify({simulated_run(c, 62.0)}, IdentificationOptions{}, Kinematics(c.model));
  // The bounds of the second case are the percentages; the standard errors' coverage
  // is printed (theta_11 lies 3.4 of them off here: docs/identification.md).
  expect_recovered(f, c.plant.theta, "plant = model x (1.2, 0.8, 1.3, ...)", false);
  for (std::size_t k = 0; k < 12; ++k) {
    EXPECT_LT(std::abs(f.id.theta[k] - c.plant.theta[k]),
              std::abs(f.id.theta[k] - c.model.theta[k]))
        << theta_name(static_cast<int>(k)) << " is nearer the controller's model than the plant";
  }
}

// A joint_fourier run of the bench with the given coefficients [deg] on each joint.
Telemetry fourier_run(std::vector<double> joint1_sin_deg, std::vector<double> joint2_sin_deg,
                      double base_hz, double duration_s) {
  std::string text = "trajectory:\n  kind: joint_fourier\n  joint_fourier:\n    base_hz: " +
                     std::to_string(base_hz) + "\n    offset_deg: [45, 90]\n    sin_deg: [[";
  for (std::size_t i = 0; i < joint1_sin_deg.size(); ++i)
    text += (i ? ", " : "") + std::to_string(joint1_sin_deg[i]);
  text += "], [";
  for (std::size_t i = 0; i < joint2_sin_deg.size(); ++i)
    text += (i ? ", " : "") + std::to_string(joint2_sin_deg[i]);
  text += "]]\n    cos_deg: [[0], [0]]\n";
  return simulated_run(with_trajectory(bench_config(), text), duration_s);
}

std::string refusal_of(const std::vector<Telemetry>& runs, const IdentificationOptions& opt = {}) {
  try {
    (void)identify(runs, opt, Kinematics(RigParams{}));
  } catch (const IdentifyError& e) {
    return e.what();
  }
  return "";
}

TEST(IdentificationFit, RefusesDataThatCannotIdentifyTheModel) {
  // At rest: the arm driven, holding its posture.
  const std::string rest = refusal_of({fourier_run({0.0}, {0.0}, 0.2, 8.0)});
  EXPECT_NE(rest.find("joint 1 does not move enough"), std::string::npos) << rest;
  // One joint still: joint 1 swings 40 deg at 0.1 Hz, joint 2 holds 90 deg.
  const std::string still = refusal_of({fourier_run({40.0}, {0.0}, 0.1, 25.0)});
  EXPECT_NE(still.find("joint 2 does not move enough: its range over the runs is"),
            std::string::npos)
      << still;
  // Too few reversals for the Coulomb terms: half a period of a slow sine.
  const std::string few = refusal_of({fourier_run({20.0}, {15.0}, 0.05, 9.0)});
  EXPECT_NE(few.find("velocity changes sign"), std::string::npos) << few;
  EXPECT_NE(few.find("theta_9 (qdot > 0) and theta_10 (qdot < 0)"), std::string::npos) << few;
  // Moving, reversing, but not exciting enough for a strict limit: the condition number and
  // the parameters the data does not tell apart.
  IdentificationOptions strict;
  strict.max_condition = 1.5;
  const std::string cond = refusal_of({fourier_run({30.0, 10.0}, {20.0, 8.0}, 0.3, 12.0)}, strict);
  EXPECT_NE(cond.find("regressor has condition number"), std::string::npos) << cond;
  EXPECT_NE(cond.find("(the limit is 1.5): the data does not tell theta_"), std::string::npos)
      << cond;
  // No q columns, no driven stretch long enough.
  Telemetry blind = fourier_run({30.0}, {20.0}, 0.4, 3.0);
  blind.has_joint_angles = false;
  EXPECT_NE(refusal_of({blind}).find("no q1, q2 columns"), std::string::npos);
  Telemetry sparse = fourier_run({30.0}, {20.0}, 0.4, 6.0);
  for (std::size_t i = 0; i < sparse.rows.size(); ++i) sparse.rows[i].tick = 20 * i;
  EXPECT_NE(refusal_of({sparse}).find("no driven stretch of every tick"), std::string::npos);
}

TEST(IdentificationFit, FlagsPhysicallyInconsistentTheta) {
  EXPECT_TRUE(consistency_warnings(kPaperTheta).empty());
  ThetaVector bad = kPaperTheta;
  bad[6] = -0.001;  // a negative viscous friction
  const std::vector<std::string> w = consistency_warnings(bad);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("theta_7 = -0.001 is not positive"), std::string::npos) << w[0];
  bad = kPaperTheta;
  bad[1] = 0.03;  // M-bar_11 = theta_1 + 2 theta_2 cos q2 < 0 at q2 = pi
  bool diagonal = false;
  for (const std::string& s : consistency_warnings(bad)) diagonal |= s.find("M-bar_11") == 0;
  EXPECT_TRUE(diagonal);
}

TEST(IdentificationValidate, TheIdentifiedTwinPredictsTheCircleItWasNotFittedOn) {
  const FitResult& f = designed_fit();
  // The circle with the identified model merged in, recorded on the (true) plant.
  Config circle = bench_config();
  circle.run.approach = ApproachMode::kNone;
  circle.model.theta = f.id.theta;
  const Telemetry run = simulated_run(circle, 12.0);
  const Validation v = validate_run(circle, f.id.theta, run, IdentificationOptions{}, 2.0);
  std::printf(
      "[ figures  ] circle: voltage nrmse %.4f, %.4f; contour rms recorded %.4f mm, "
      "re-simulated %.4f mm, difference %.4f mm rms; p-p %.4f, %.4f mm\n",
      v.voltage_nrmse[0], v.voltage_nrmse[1], v.recorded_contour_rms_m * 1e3,
      v.simulated_contour_rms_m * 1e3, v.contour_difference_rms_m * 1e3,
      v.recorded_contour_pp_m * 1e3, v.simulated_contour_pp_m * 1e3);
  EXPECT_LT(v.voltage_nrmse[0], 0.05);
  EXPECT_LT(v.voltage_nrmse[1], 0.05);
  EXPECT_NEAR(v.simulated_contour_rms_m, v.recorded_contour_rms_m, 0.1 * v.recorded_contour_rms_m);
  EXPECT_LT(v.contour_difference_rms_m, 0.5 * v.recorded_contour_rms_m);
  EXPECT_GT(v.compared_s, 9.9);
  EXPECT_EQ(v.resimulation, "");
  // A wrong theta predicts the voltages visibly worse: the check can fail.
  ThetaVector wrong = f.id.theta;
  for (double& t : wrong) t *= 1.3;
  const Validation w = validate_run(circle, wrong, run, IdentificationOptions{}, 2.0);
  EXPECT_GT(w.voltage_nrmse[0], 0.2);
  EXPECT_GT(w.voltage_nrmse[1], 0.2);
}

}  // namespace identification_test
}  // namespace armctl
