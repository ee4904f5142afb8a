#include "commands/identify_cmd.h"

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "analysis/telemetry_read.h"
#include "base/json.h"
#include "config/config.h"
#include "config/input_file.h"
#include "identification/excitation.h"
#include "identification/fit.h"
#include "identification/regressor.h"
#include "identification/theta_fragment.h"
#include "identification/validation.h"
#include "runtime/metrics.h"

namespace armctl {

namespace {

constexpr std::size_t kMaxFitRuns = 16;

// A fragment given on the command line: its mistakes are bad input (exit status 2).
IdentifiedTheta read_fragment(const std::string& path, const char* what) {
  try {
    return parse_theta_fragment(read_named_file(path, what), path);
  } catch (const IdentifyError& e) {
    throw UsageError(e.what());
  }
}

Json theta_json(const ThetaVector& t) { return Json(std::vector<double>(t.begin(), t.end())); }

std::vector<Telemetry> read_runs(const std::vector<std::string>& paths) {
  std::vector<Telemetry> runs;
  for (const std::string& p : paths) {
    try {
      runs.push_back(read_telemetry_csv(p));
    } catch (const std::exception& e) {
      throw UsageError(e.what());
    }
  }
  return runs;
}

// "4.2", or "singular" for a regressor that cannot identify every parameter at all.
std::string condition_text(double c) {
  if (!(c < 1e15)) return "singular";
  char s[32];
  std::snprintf(s, sizeof s, "%.4g", c);
  return s;
}

// ---- design ---------------------------------------------------------------------------------

struct DesignFlags {
  std::optional<std::string> config, out;
  std::optional<double> duration_s, period_s, max_speed, max_accel, voltage_share;
  std::optional<long long> harmonics, seed;
  bool json = false;
};

int design_command(const DesignFlags& f) {
  const auto cfg = load_config_or_throw(*f.config);
  ExcitationOptions o;
  o.duration_s = f.duration_s.value_or(o.duration_s);
  o.period_s = f.period_s.value_or(o.period_s);
  o.max_speed_rad_s = f.max_speed.value_or(o.max_speed_rad_s);
  o.max_accel_rad_s2 = f.max_accel.value_or(o.max_accel_rad_s2);
  o.voltage_share = f.voltage_share.value_or(o.voltage_share);
  o.harmonics = static_cast<int>(f.harmonics.value_or(o.harmonics));
  o.seed = static_cast<std::uint64_t>(f.seed.value_or(1));
  if (o.voltage_share > 1.0) throw UsageError("--voltage-share: expected a fraction in (0, 1]");
  const ExcitationDesign d = design_excitation(*cfg, o);
  char comment[640];
  std::snprintf(comment, sizeof comment,
                "armctl identify design: an excitation for %s (seed %llu)\n"
                "%d harmonics of %.6g Hz per joint, %g s; starts and ends at rest at plant.q0_deg\n"
                "condition number %.4g (a plain sinusoid: %s); max speed %.3g rad/s, accel "
                "%.3g rad/s^2, model voltage %.3g V\n"
                "run it: armctl start --trajectory THIS_FILE (telemetry.decimation: 1), then "
                "armctl identify fit",
                f.config->c_str(), static_cast<unsigned long long>(o.seed), o.harmonics,
                d.fourier.base_hz, d.duration_s, d.condition_number,
                condition_text(d.sinusoid_condition_number).c_str(), d.max_speed_rad_s,
                d.max_accel_rad_s2, d.max_model_voltage_V);
  write_named_file(*f.out, excitation_yaml(d, comment), "--out");
  const std::string sinusoid = condition_text(d.sinusoid_condition_number);
  if (f.json) {
    const auto finite = [](double v) {
      return std::isfinite(v) && v < 1e15 ? Json(v) : Json(nullptr);
    };
    std::puts(json_text(Json{{"out", *f.out},
                             {"condition_number", finite(d.condition_number)},
                             {"sinusoid_condition_number", finite(d.sinusoid_condition_number)},
                             {"base_hz", d.fourier.base_hz},
                             {"duration_s", d.duration_s},
                             {"max_speed_rad_s", d.max_speed_rad_s},
                             {"max_accel_rad_s2", d.max_accel_rad_s2},
                             {"max_model_voltage_V", d.max_model_voltage_V},
                             {"scaled_down", d.scaled_down}})
                  .c_str());
  } else {
    std::printf(
        "wrote %s: condition number %.4g (a plain sinusoid under the same limits: %s)\n"
        "max speed %.3g rad/s, max accel %.3g rad/s^2, model voltage %.3g V\n",
        f.out->c_str(), d.condition_number, sinusoid.c_str(), d.max_speed_rad_s, d.max_accel_rad_s2,
        d.max_model_voltage_V);
  }
  return 0;
}

// The flags of `armctl identify design`.
void add_design_flags(CLI::App& app, DesignFlags& f) {
  cli::text(app, "--config", f.config, "the rig's configuration (limits, model)", "FILE")
      ->required();
  cli::text(app, "--out", f.out, "the trajectory file to write", "excite.yaml")->required();
  cli::number(app, "--duration", f.duration_s, "the run's length (default 60 s)", cli::kSeconds);
  cli::number(app, "--period", f.period_s, "the base period (default 5 s)", cli::kSeconds);
  cli::integer(app, "--harmonics", f.harmonics, "harmonics per joint (default 5)", 1, 12);
  cli::number(app, "--max-speed", f.max_speed, "joint speed limit (default 6 rad/s)",
              cli::Unit{"rad/s", "RAD_S"});
  cli::number(app, "--max-accel", f.max_accel, "joint acceleration limit (default 60 rad/s^2)",
              cli::Unit{"rad/s^2", "RAD_S2"});
  cli::number(app, "--voltage-share", f.voltage_share,
              "of limits.u_max_V the model may predict (default 0.5)", cli::Unit{"share", "F"});
  cli::integer(app, "--seed", f.seed, "the optimiser's seed (default 1)", 0, 1LL << 62);
  cli::flag(app, "--json", f.json, "print one JSON object");
}

// ---- fit ------------------------------------------------------------------------------------

struct FitFlags {
  std::vector<std::string> runs;
  std::optional<std::string> config, out;
  std::optional<double> cutoff_hz, max_condition;
  std::optional<long long> min_reversals, draws;
  bool plant = false, json = false, least_squares = false;
};

IdentificationOptions fit_options(const FitFlags& f) {
  IdentificationOptions o;
  o.cutoff_hz = f.cutoff_hz.value_or(o.cutoff_hz);
  o.max_condition = f.max_condition.value_or(o.max_condition);
  o.min_reversals = static_cast<int>(f.min_reversals.value_or(o.min_reversals));
  o.instrumental = !f.least_squares;
  o.resolution_draws = static_cast<int>(f.draws.value_or(o.resolution_draws));
  return o;
}

// The residual against its floor and the structure tests' figures (residual_check.h).
Json residual_json(const JointResidual& x) {
  const auto figures = [](const ResidualStructure& s) {
    return Json{{"rms_V", s.rms_V},
                {"slow_rms_V", s.slow_rms_V},
                {"ripple_cycles_per_rev", s.ripple_cycles_per_rev},
                {"ripple_share", s.ripple_share},
                {"ripple_amplitude_V", s.ripple_amplitude_V},
                {"rate_share", s.rate_share},
                {"delay_s", s.delay_s}};
  };
  return Json{{"floor_rms_V", x.floor.rms_V},
              {"residual_to_floor", x.ratio},
              {"fit", figures(x.fit)},
              {"floor", figures(x.floor)}};
}

void print_fit(const FitResult& r) {
  std::printf("%-9s %12s %12s %9s\n", "parameter", "estimate", "std error", "rel. se");
  for (int k = 0; k < 12; ++k) {
    const auto i = static_cast<std::size_t>(k);
    std::printf("%-9s %12.6g %12.3g %8.2f%%\n", theta_name(k), r.id.theta[i], r.id.std_error[i],
                100.0 * r.id.std_error[i] / std::abs(r.id.theta[i]));
  }
  for (int j = 0; j < 2; ++j) {
    std::printf("joint %d: %zu rows, condition number %.4g, residual %.3g V rms of %.3g V\n", j + 1,
                r.joint[j].rows, r.joint[j].condition_number, r.joint[j].residual_rms_V,
                r.joint[j].fu_rms_V);
  }
  std::printf("excitation: ranges %.1f, %.1f deg; velocity reversals %d, %d; %.1f s used\n",
              r.stats.range_deg[0], r.stats.range_deg[1], r.stats.reversals[0],
              r.stats.reversals[1], r.stats.used_s);
  if (r.residual.made) {
    for (int j = 0; j < 2; ++j) {
      const JointResidual& x = r.residual.joint[j];
      std::printf(
          "joint %d: residual %.3g V rms against the encoders' floor of %.3g V: ratio %.2f\n",
          j + 1, x.fit.rms_V, x.floor.rms_V, x.ratio);
    }
  }
  for (const std::string& w : r.id.warnings) std::printf("warning: %s\n", w.c_str());
  for (const std::string& n : r.notes) std::printf("note: %s\n", n.c_str());
}

int fit_command(const FitFlags& f) {
  if (f.runs.size() > kMaxFitRuns) throw UsageError("at most 16 runs");
  const std::vector<Telemetry> runs = read_runs(f.runs);
  RigParams arm;
  IdentificationOptions opt = fit_options(f);
  if (f.config) {
    const auto cfg = load_config_or_throw(*f.config);
    arm = cfg->model;
    opt.u_max_V = {cfg->limits.u_max_V(0), cfg->limits.u_max_V(1)};  // the run's voltage bound
    opt.encoder_noise_std_rad = cfg->plant.noise_std_rad;  // the floor's (residual_check.h)
  }
  FitResult r = identify(runs, opt, Kinematics(arm));
  r.id.runs = f.runs;
  r.id.for_plant = f.plant;
  if (f.out) {
    char comment[256];
    std::snprintf(comment, sizeof comment,
                  "armctl identify fit: theta from %zu run(s), %zu rows per joint, condition "
                  "number %.4g\nmerge it: armctl identify merge THIS_FILE --merge-into CONFIG "
                  "--out NEW.yaml",
                  runs.size(), r.id.rows, r.id.condition_number);
    write_named_file(*f.out, theta_fragment(r.id, comment), "--out");
  }
  if (f.json) {
    Json joints = Json::array();
    for (std::size_t k = 0; k < 2; ++k) {
      const JointFit& j = r.joint[k];
      Json joint{{"rows", j.rows},
                 {"condition_number", j.condition_number},
                 {"residual_rms_V", j.residual_rms_V},
                 {"fu_rms_V", j.fu_rms_V}};
      if (r.residual.made) joint["residual"] = residual_json(r.residual.joint[k]);
      joints.push_back(joint);
    }
    std::puts(json_text(Json{{"theta", theta_json(r.id.theta)},
                             {"theta_std_error", theta_json(r.id.std_error)},
                             {"condition_number", r.id.condition_number},
                             {"joints", joints},
                             {"reversals", {r.stats.reversals[0], r.stats.reversals[1]}},
                             {"range_deg", {r.stats.range_deg[0], r.stats.range_deg[1]}},
                             {"consistent", r.id.consistent},
                             {"warnings", r.id.warnings},
                             {"notes", r.notes}})
                  .c_str());
  } else {
    print_fit(r);
    if (f.out) std::printf("wrote %s\n", f.out->c_str());
  }
  return 0;
}

// The flags of `armctl identify fit`.
void add_fit_flags(CLI::App& app, FitFlags& f) {
  app.add_option("runs", f.runs, "telemetry CSV files of excitation runs (every tick)")
      ->required()
      ->expected(1, static_cast<int>(kMaxFitRuns))
      ->type_name("RUN.csv");
  cli::text(app, "--config", f.config,
            "the arm's link lengths and limits.u_max_V (default the paper's, 10 V)", "FILE");
  cli::text(app, "--out", f.out, "write the theta fragment here", "theta.yaml");
  cli::flag(app, "--plant", f.plant, "the fragment also sets plant.theta (the bench's arm)");
  cli::number(app, "--cutoff", f.cutoff_hz, "the filter's cut-off (default 8 Hz)", cli::kHertz);
  cli::number(app, "--max-condition", f.max_condition,
              "refuse a regressor worse conditioned (default 200)", cli::Unit{"", "N"});
  cli::integer(app, "--min-reversals", f.min_reversals,
               "velocity sign changes needed per joint (default 4)", 0, 1000000);
  cli::integer(app, "--resolution-draws", f.draws,
               "dithered refits sizing the encoders' share of the standard errors (default 16)", 0,
               1000);
  cli::flag(app, "--least-squares", f.least_squares,
            "plain weighted least squares, without the reference as instrument");
  cli::flag(app, "--json", f.json, "print one JSON object");
}

// ---- validate and merge ---------------------------------------------------------------------

struct ValidateFlags {
  std::optional<std::string> config, theta, run;
  std::optional<double> settle_s;
  bool json = false;
};

int validate_command(const ValidateFlags& f) {
  const auto cfg = load_config_or_throw(*f.config);
  ThetaVector twin = cfg->model.theta;
  if (f.theta) twin = read_fragment(*f.theta, "--theta").theta;
  const Telemetry run = read_runs({*f.run}).front();
  const Validation v =
      validate_run(*cfg, twin, run, IdentificationOptions{}, f.settle_s.value_or(kDefaultSettleS));
  if (f.json) {
    std::puts(json_text(Json{{"voltage_nrmse", {v.voltage_nrmse[0], v.voltage_nrmse[1]}},
                             {"fu_rms_V", {v.fu_rms_V[0], v.fu_rms_V[1]}},
                             {"recorded_contour_rms_m", v.recorded_contour_rms_m},
                             {"simulated_contour_rms_m", v.simulated_contour_rms_m},
                             {"recorded_contour_pp_m", v.recorded_contour_pp_m},
                             {"simulated_contour_pp_m", v.simulated_contour_pp_m},
                             {"contour_difference_rms_m", v.contour_difference_rms_m},
                             {"compared_s", v.compared_s},
                             {"resimulation", v.resimulation}})
                  .c_str());
    return 0;
  }
  std::printf("voltages predicted along the measured motion (filtered, %zu rows):\n",
              v.voltage_rows);
  for (int j = 0; j < 2; ++j) {
    std::printf("  joint %d: normalised rms error %.3f (of %.3g V rms)\n", j + 1,
                v.voltage_nrmse[j], v.fu_rms_V[j]);
  }
  std::printf("re-simulation on the identified arm, %.1f s compared:\n", v.compared_s);
  std::printf(
      "  contouring error rms: recorded %.4g mm, simulated %.4g mm (difference %.4g mm rms)\n",
      v.recorded_contour_rms_m * 1e3, v.simulated_contour_rms_m * 1e3,
      v.contour_difference_rms_m * 1e3);
  std::printf("  contouring error p-p: recorded %.4g mm, simulated %.4g mm\n",
              v.recorded_contour_pp_m * 1e3, v.simulated_contour_pp_m * 1e3);
  if (!v.resimulation.empty()) std::printf("note: %s\n", v.resimulation.c_str());
  return 0;
}

struct MergeFlags {
  std::optional<std::string> fragment, merge_into, out;
  bool plant = false;
};

int merge_command(const MergeFlags& f) {
  const IdentifiedTheta id = read_fragment(*f.fragment, "THETA");
  const bool plant = f.plant || id.for_plant;
  std::string text = read_named_file(*f.merge_into, "--merge-into");
  const ConfigResult before = parse_config(text, *f.merge_into);
  if (!before.config) throw UsageError("--merge-into: " + before.errors.front());
  // plant.theta defaults to model.theta: left to default, the simulated arm would change with
  // the model (and plant.theta needs a restart, so the reload would be refused). It is pinned
  // to the arm's theta in force first, unless the fragment is for the plant too.
  // On the rig's backend the simulated arm is not there (and its keys reload freely): no pin.
  const bool pin = !plant && before.config->hal.backend == HalBackend::kSim &&
                   before.config->plant.theta != id.theta;
  if (pin) text = merge_theta(text, before.config->plant.theta, true, *f.out);
  const std::string merged = merge_theta(text, id.theta, plant, *f.out);
  write_named_file(*f.out, merged, "--out");
  std::printf("wrote %s: %s with model.theta%s of %s\n", f.out->c_str(), f.merge_into->c_str(),
              plant ? " and plant.theta" : "", f.fragment->c_str());
  if (pin) {
    std::printf(
        "plant.theta (the simulated arm) is kept as it was, now written out: it "
        "defaulted to model.theta\n");
  }
  if (!id.consistent) {
    std::printf("warning: %s flags the theta as physically inconsistent:\n", f.fragment->c_str());
    for (const std::string& w : id.warnings) std::printf("  %s\n", w.c_str());
  }
  return 0;
}

}  // namespace

cli::Command add_identify_command(CLI::App& parent) {
  CLI::App* app = parent.add_subcommand(
      "identify",
      "Fits the model's theta to the rig from its telemetry: design, fit, validate, "
      "merge (docs/identification.md)");
  app->require_subcommand(1);
  const auto design = std::make_shared<DesignFlags>();
  const auto fit = std::make_shared<FitFlags>();
  const auto validate = std::make_shared<ValidateFlags>();
  const auto merge = std::make_shared<MergeFlags>();
  CLI::App* design_app = app->add_subcommand(
      "design",
      "Writes an excitation trajectory (joint_fourier) minimising the regressor's "
      "condition number within the rig's limits");
  add_design_flags(*design_app, *design);
  CLI::App* fit_app = app->add_subcommand(
      "fit",
      "Identifies theta from telemetry (weighted least squares, the reference as "
      "instrument) with each parameter's standard error");
  add_fit_flags(*fit_app, *fit);
  CLI::App* validate_app =
      app->add_subcommand("validate",
                          "Checks a theta on a run it was not fitted on: predicted voltages and a "
                          "re-simulated contouring error");
  cli::text(*validate_app, "--config", validate->config, "the configuration the run used", "FILE")
      ->required();
  cli::text(*validate_app, "--theta", validate->theta,
            "the simulated arm's theta (default the configuration's model.theta)", "theta.yaml");
  validate_app->add_option("run", validate->run, "the run's telemetry CSV")
      ->required()
      ->type_name("RUN.csv");
  cli::number(*validate_app, "--settle", validate->settle_s,
              "trajectory time left out at the start (default 2 s)", cli::kSeconds, true);
  cli::flag(*validate_app, "--json", validate->json, "print one JSON object");
  CLI::App* merge_app = app->add_subcommand(
      "merge", "Writes a copy of a configuration with a fragment's theta (comments kept)");
  merge_app->add_option("fragment", merge->fragment, "the fragment of identify fit")
      ->required()
      ->type_name("theta.yaml");
  cli::text(*merge_app, "--merge-into", merge->merge_into, "the configuration", "FILE")->required();
  cli::text(*merge_app, "--out", merge->out, "the merged copy (FILE is not changed)", "NEW.yaml")
      ->required();
  cli::flag(*merge_app, "--plant", merge->plant, "also set plant.theta (the bench's arm)");
  return {app, [=]() {
            try {
              if (design_app->parsed()) return design_command(*design);
              if (fit_app->parsed()) return fit_command(*fit);
              if (validate_app->parsed()) return validate_command(*validate);
              return merge_command(*merge);
            } catch (const IdentifyError& e) {
              std::fprintf(stderr, "armctl identify: %s\n", e.what());
              return 1;
            }
          }};
}

}  // namespace armctl
