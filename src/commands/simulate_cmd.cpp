#include "commands/simulate_cmd.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <stdexcept>

#include "base/json.h"
#include "cli/cli.h"
#include "config/schema.h"
#include "hal/sim/sim_config.h"
#include "runtime/offline_sim.h"

namespace armctl {

namespace {

// The settle time must leave something to measure; the message blames the flag that was given
// (--settle defaults to 2 s, so a short --duration alone is the duration's fault).
void check_settle(bool settle_given, const SimulationOptions& opt) {
  if (opt.settle_s < opt.duration_s) return;
  char buf[200];
  if (settle_given) {
    std::snprintf(buf, sizeof buf, "--settle: expected less than --duration (%g s), got %g s",
                  opt.duration_s, opt.settle_s);
  } else {
    std::snprintf(buf, sizeof buf,
                  "--duration: %g s leaves nothing after the default settle time of %g s; give "
                  "a longer --duration or a shorter --settle",
                  opt.duration_s, opt.settle_s);
  }
  throw UsageError(buf);
}

// --duration and --settle, shared by simulate and compare.
struct RunLengthFlags {
  std::optional<double> duration_s, settle_s;
  void add(CLI::App& app) {
    cli::number(app, "--duration", duration_s, "simulated time (default 10 s)", cli::kSeconds);
    cli::number(app, "--settle", settle_s,
                "time left out of the error figures at the start (default 2 s)", cli::kSeconds,
                true);
  }
  [[nodiscard]] SimulationOptions options() const {
    SimulationOptions opt;
    opt.duration_s = duration_s.value_or(10.0);
    opt.settle_s = settle_s.value_or(kDefaultSettleS);
    check_settle(settle_s.has_value(), opt);
    return opt;
  }
};

// The paper's experimental peak-to-peak contouring errors (Section 4.5) [m].
constexpr double kPaperInverseDynamicsPp = 0.0071;
constexpr double kPaperSyntheticVelocityPp = 0.0022;

Json result_json(const SimulationResult& r) {
  Json o{{"controller", to_string(r.controller)},
         {"duration_s", r.duration_s},
         {"settle_s", r.settle_s},
         {"counts_per_rev", r.counts_per_rev},
         {"contour_pp_m", r.contour_pp_m},
         {"contour_rms_m", r.contour_rms_m},
         {"contour_true_pp_m", r.contour_true_pp_m},
         {"track_max_m", r.track_max_m},
         {"track_rms_m", r.track_rms_m},
         {"max_abs_u_V", r.max_abs_u_V},
         {"ticks", r.ticks},
         {"fault", r.fault == FaultCode::kNone ? "none" : to_string(r.fault)}};
  if (r.start_refusal) o["start_refusal"] = *r.start_refusal;
  return o;
}

struct SimulateFlags {
  std::optional<std::string> config, controller, telemetry, trajectory, approach;
  std::optional<long long> counts_per_rev;
  std::optional<double> encoder_phase;
  RunLengthFlags length;
  bool json = false, exact_velocity = false;
};

int simulate(const SimulateFlags& f) {
  auto base = load_config_or_throw(*f.config, f.trajectory.value_or(""));
  Config cfg = *base;
  if (f.approach) {
    if (*f.approach != "smooth" && *f.approach != "none") {
      throw UsageError("--approach: expected smooth or none, got '" + *f.approach + "'");
    }
    cfg.run.approach = *f.approach == "smooth" ? ApproachMode::kSmooth : ApproachMode::kNone;
  }
  if (f.controller && !parse_controller_kind(f.controller->c_str(), cfg.controller.type)) {
    throw UsageError("--controller: expected " + controller_names(" or ") + ", got '" +
                     *f.controller + "'");
  }
  if (f.counts_per_rev) cfg.plant.counts_per_rev = static_cast<int>(*f.counts_per_rev);
  if (f.encoder_phase) cfg.plant.encoder_phase << *f.encoder_phase, *f.encoder_phase;
  SimulationOptions opt = f.length.options();
  opt.telemetry_path = f.telemetry.value_or("");
  opt.exact_velocity = f.exact_velocity;
  const auto t0 = std::chrono::steady_clock::now();
  const SimulationResult r = run_offline(cfg, opt);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (f.json) {
    std::cout << json_text(result_json(r)) << "\n";
  } else {
    std::printf("controller       %s\n", to_string(r.controller));
    std::printf("counts/rev       %d%s\n", r.counts_per_rev,
                r.counts_per_rev == 0 ? " (exact positions)" : "");
    std::printf("duration         %.3f s (settle %.3f s), %llu ticks, %.1f ms of compute\n",
                r.duration_s, r.settle_s, static_cast<unsigned long long>(r.ticks), wall * 1e3);
    std::printf("contour p-p      %.6f m\n", r.contour_pp_m);
    std::printf("contour rms      %.6f m\n", r.contour_rms_m);
    std::printf("contour p-p true %.6f m (the plant's true position, which the rig cannot see)\n",
                r.contour_true_pp_m);
    std::printf("tracking |yd-y|  max %.6f m, rms %.6f m\n", r.track_max_m, r.track_rms_m);
    std::printf("max |u|          %.3f V\n", r.max_abs_u_V);
    if (r.fault != FaultCode::kNone) {
      std::printf("FAULT            %s at t = %.3f s\n", to_string(r.fault), r.fault_t_s);
    }
  }
  if (r.start_refusal) {
    std::fprintf(stderr, "armctl simulate: %s; the arm never moved\n", r.start_refusal->c_str());
    return 1;
  }
  return r.fault == FaultCode::kNone ? 0 : 1;
}

struct CompareFlags {
  std::optional<std::string> config;
  RunLengthFlags length;
  bool json = false;
};

struct CompareRow {
  int counts;
  double phase;  // encoder phase of both joints; NaN for exact positions
  SimulationResult id, sv;
};

double improvement(double id, double sv) { return 100.0 * (id - sv) / id; }

void print_compare_json(const std::vector<CompareRow>& rows, const std::string& path,
                        const SimulationOptions& opt) {
  Json list = Json::array();
  for (const CompareRow& row : rows) {
    list.push_back(
        Json{{"counts_per_rev", row.counts},
             {"encoder_phase", row.phase},
             {"inverse_dynamics", result_json(row.id)},
             {"synthetic_velocity", result_json(row.sv)},
             {"improvement_pct", improvement(row.id.contour_pp_m, row.sv.contour_pp_m)}});
  }
  const Json paper{
      {"inverse_dynamics_pp_m", kPaperInverseDynamicsPp},
      {"synthetic_velocity_pp_m", kPaperSyntheticVelocityPp},
      {"improvement_pct", improvement(kPaperInverseDynamicsPp, kPaperSyntheticVelocityPp)}};
  std::cout << json_text(Json{{"config", path},
                              {"duration_s", opt.duration_s},
                              {"settle_s", opt.settle_s},
                              {"simulation", std::move(list)},
                              {"paper_experiment", paper}})
            << "\n";
}

void print_compare_text(const std::vector<CompareRow>& rows, const std::string& path,
                        const Config& cfg, const SimulationOptions& opt) {
  std::printf(
      "Section 4.5: peak-to-peak contouring error e_C after %.1f s of settling, %.1f s runs\n",
      opt.settle_s, opt.duration_s);
  std::printf("config %s, %d RK4 steps per %.0f ms sample\n", path.c_str(), cfg.plant.substeps,
              cfg.loop.period_s * 1e3);
  std::printf(
      "measured: e_C of the encoder-measured position (what the rig, and the paper, see)\n"
      "true:     e_C of the plant's true position (only a simulation can know it)\n\n");
  std::printf("%-34s %9s %9s %7s   %9s %9s   %s\n", "", "inv. dyn.", "syn. vel.", "improv.",
              "inv. dyn.", "syn. vel.", "max|u| [V]");
  std::printf("%-34s %9s %9s %7s   %9s %9s\n", "source", "meas. [m]", "meas. [m]", "", "true [m]",
              "true [m]");
  std::printf("%-34s %9.4f %9.4f %6.0f%%   %9s %9s   %s\n", "paper, experiment (rig)",
              kPaperInverseDynamicsPp, kPaperSyntheticVelocityPp,
              improvement(kPaperInverseDynamicsPp, kPaperSyntheticVelocityPp), "-", "-", "-");
  // With plant.unmodeled on, the simulated arm is no longer the model alone: say so.
  const bool bench = unmodeled_params(cfg.plant.unmodeled).any();
  const char* source = bench ? "bench" : "model";
  for (const CompareRow& row : rows) {
    char label[64];
    if (row.counts == 0) {
      std::snprintf(label, sizeof label, "%s, exact positions", source);
    } else {
      std::snprintf(label, sizeof label, "%s, %d counts/rev, phase %.2f", source, row.counts,
                    row.phase);
    }
    std::printf("%-34s %9.4f %9.4f %6.0f%%   %9.4f %9.4f   %4.2f / %4.2f\n", label,
                row.id.contour_pp_m, row.sv.contour_pp_m,
                improvement(row.id.contour_pp_m, row.sv.contour_pp_m), row.id.contour_true_pp_m,
                row.sv.contour_true_pp_m, row.id.max_abs_u_V, row.sv.max_abs_u_V);
  }
  if (bench) {
    std::printf(
        "\nThe bench rows are the paper's model (43)-(48) with Table 1 and plant.unmodeled's "
        "effects\n"
        "(stick/slip friction, cogging, amplifier lag, D/A steps, output delay; docs/bench.md). "
        "PWM,\n"
        "parameter error and flexibility are still absent. Phase is where the first encoder "
        "edge\n"
        "lies (0.5 = rounding, 0 = truncation). See README, \"Simulation against the paper\".\n");
    return;
  }
  std::printf(
      "\nThe model rows are the paper's model (43)-(48) with Table 1, unfudged: it lacks the "
      "rig's\n"
      "unmodelled effects (amplifier dynamics and PWM, cogging, parameter error, flexibility),\n"
      "so its errors are smaller than the experiment's. Phase is where the first encoder edge\n"
      "lies (0.5 = rounding, 0 = truncation). See README, \"Simulation against the paper\".\n");
}

int compare(const CompareFlags& f) {
  std::string path = ARMCTL_DEFAULT_SIM_CONFIG;
  if (access(path.c_str(), R_OK) != 0) path = ARMCTL_INSTALLED_SIM_CONFIG;
  if (f.config) path = *f.config;
  const auto base = load_config_or_throw(path);
  const SimulationOptions opt = f.length.options();
  std::vector<CompareRow> rows;
  const double cfg_phase = base->plant.encoder_phase(0);
  const double other_phase = cfg_phase == 0.0 ? 0.5 : 0.0;
  for (const auto& [counts, phase] : std::vector<std::pair<int, double>>{{2000, cfg_phase},
                                                                         {8000, cfg_phase},
                                                                         {2000, other_phase},
                                                                         {8000, other_phase},
                                                                         {0, NAN}}) {
    Config cfg = *base;
    cfg.plant.counts_per_rev = counts;
    if (!std::isnan(phase)) cfg.plant.encoder_phase << phase, phase;
    CompareRow row{counts, phase, {}, {}};
    cfg.controller.type = ControllerKind::kInverseDynamics;
    row.id = run_offline(cfg, opt);
    cfg.controller.type = ControllerKind::kSyntheticVelocity;
    row.sv = run_offline(cfg, opt);
    rows.push_back(row);
  }
  if (f.json) {
    print_compare_json(rows, path, opt);
  } else {
    print_compare_text(rows, path, *base, opt);
  }
  return 0;
}

}  // namespace

cli::Command add_simulate_command(CLI::App& parent) {
  auto f = std::make_shared<SimulateFlags>();
  CLI::App* app = parent.add_subcommand(
      "simulate",
      "Runs the configured loop offline on the simulated plant and prints the "
      "contouring error (exit status 1 if it faults or the start is refused)");
  cli::text(*app, "--config", f->config, "the configuration file", "FILE")->required();
  cli::text(*app, "--controller", f->controller, controller_names(" | ") + " (default: the file's)",
            "NAME");
  cli::text(*app, "--trajectory", f->trajectory,
            "run the trajectory: section of this file instead (as armctl start --trajectory)",
            "FILE");
  cli::text(*app, "--approach", f->approach, "smooth | none (default: the file's run.approach)",
            "MODE");
  f->length.add(*app);
  cli::integer(*app, "--counts-per-rev", f->counts_per_rev,
               "encoder resolution (0: exact positions; default: the file's)", 0, 1 << 24);
  app->add_option_function<std::string>(
         "--encoder-phase", [f](const std::string& v) { f->encoder_phase = std::stod(v); },
         "where the first encoder edge lies, in [0, 1), both joints")
      ->check(CLI::Validator(
          [](std::string& v) -> std::string {
            double p = -1.0;
            try {
              std::size_t used = 0;
              p = std::stod(v, &used);
              if (used != v.size()) p = -1.0;
            } catch (const std::exception&) {
            }
            return p >= 0.0 && p < 1.0 ? "" : "expected a phase in [0, 1), got '" + v + "'";
          },
          "", ""))
      ->type_name("P");
  cli::text(*app, "--telemetry", f->telemetry, "write one CSV row per tick here", "FILE.csv");
  cli::flag(*app, "--exact-velocity", f->exact_velocity,
            "give the controller the plant's true joint velocity (a study, not the rig)");
  cli::flag(*app, "--json", f->json, "print one JSON object");
  return {app, [f] { return simulate(*f); }};
}

cli::Command add_compare_command(CLI::App& parent) {
  auto f = std::make_shared<CompareFlags>();
  CLI::App* app = parent.add_subcommand(
      "compare",
      "Both controllers at 2000 and 8000 counts/rev and exact positions, against the "
      "paper's experiment (Section 4.5)");
  cli::text(*app, "--config", f->config, "the configuration file (default: the bench's)", "FILE");
  f->length.add(*app);
  cli::flag(*app, "--json", f->json, "print one JSON object");
  return {app, [f] { return compare(*f); }};
}

}  // namespace armctl
