#include "commands/tune_cmd.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>
#include <thread>

#include "base/json.h"
#include "base/numbers.h"
#include "cli/cli.h"
#include "config/input_file.h"
#include "config/schema.h"
#include "identification/theta_fragment.h"
#include "runtime/metrics.h"
#include "tuning/errors.h"
#include "tuning/evaluation.h"
#include "tuning/gain_space.h"
#include "tuning/gains_yaml.h"
#include "tuning/text.h"

namespace armctl {

namespace {

class Progress {
 public:
  explicit Progress(bool quiet) : quiet_(quiet), tty_(isatty(STDERR_FILENO) != 0) {}
  void operator()(std::size_t done, std::size_t total) {
    if (quiet_ || total == 0) return;
    const double t = elapsed();
    if (tty_) {
      constexpr int kWidth = 30;
      const int filled = static_cast<int>(kWidth * done / total);
      const double eta =
          done ? t * static_cast<double>(total - done) / static_cast<double>(done) : 0.0;
      std::fprintf(stderr, "\rtune [%s%s] %zu/%zu runs  %.1f s  eta %.1f s ",
                   std::string(static_cast<std::size_t>(filled), '#').c_str(),
                   std::string(static_cast<std::size_t>(kWidth - filled), '-').c_str(), done, total,
                   t, eta);
      if (done == total) std::fputc('\n', stderr);
      std::fflush(stderr);
    } else {
      const std::size_t decile = 10 * done / total;
      if (decile > last_decile_ || (done == total && !finished_)) {
        last_decile_ = decile;
        finished_ = done == total;
        std::fprintf(stderr, "tune: %zu/%zu runs (%zu %%), %.1f s\n", done, total,
                     100 * done / total, t);
      }
    }
  }
  [[nodiscard]] double elapsed() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  }

 private:
  bool quiet_, tty_;
  std::size_t last_decile_ = 0;
  bool finished_ = false;
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

Json gains_json(const GainSpace& space, const Config& base, const std::vector<double>& p) {
  ControllerConfig c = base.controller;
  apply_gains(space, p, c);
  Json o = Json::object();
  for (const std::string& k : gain_keys(space.controller)) {
    const Vec2* v = gain_ref(c, gain_section_name(space.controller), k);
    o[k] = json_pair((*v)(0), (*v)(1));
  }
  return o;
}

struct TuneFlags {
  std::optional<std::string> config, controller, grid, out, merge_into, fragment, mismatch_from;
  std::optional<long long> samples, seed, jobs, top;
  std::optional<double> mismatch, sigmas, duration_s, settle_s;
  bool json = false, quiet = false;
};

// --fragment F --merge-into FILE --out NEW.yaml: an earlier fragment into a configuration.
int merge_fragment(const TuneFlags& f) {
  if (!f.merge_into) throw UsageError("--fragment: expected --merge-into FILE --out NEW.yaml");
  if (f.grid) throw UsageError("--fragment: merges a fragment; leave out --grid");
  const auto gains = parse_fragment(read_named_file(*f.fragment, "--fragment"), *f.fragment);
  const std::string merged =
      merge_gains(read_named_file(*f.merge_into, "--merge-into"), gains, *f.out);
  write_named_file(*f.out, merged, "--out");
  std::printf("wrote %s: %s with the gains of %s\n", f.out->c_str(), f.merge_into->c_str(),
              f.fragment->c_str());
  return 0;
}

// What a search runs: the base configuration, the gain space, its points and the options.
struct TunePlan {
  Config base;
  ControllerKind kind{};
  bool lhs = false;
  std::uint64_t seed = 1;
  GainSpace space;
  std::vector<std::vector<double>> points;
  TuneOptions opt;
  std::size_t top = 10;
  std::string mismatch_from;  // the theta fragment the plants come from ("": --mismatch's)
  double sigmas = 0.0;        // their distance from the identified theta [standard errors]
};

// --mismatch-from FILE [--sigmas K]: the plants of an identified theta and its standard errors.
void plan_identified_plants(const TuneFlags& f, TunePlan& p) {
  if (f.sigmas && !f.mismatch_from) throw UsageError("--sigmas: only with --mismatch-from FILE");
  if (!f.mismatch_from) return;
  if (f.mismatch) {
    throw UsageError(
        "--mismatch-from: leave out --mismatch (the plants come from the fragment's theta and "
        "its standard errors)");
  }
  IdentifiedTheta id;
  try {
    id = parse_theta_fragment(read_named_file(*f.mismatch_from, "--mismatch-from"),
                              *f.mismatch_from);
  } catch (const IdentifyError& e) {
    throw UsageError(std::string("--mismatch-from: ") + e.what());
  }
  p.mismatch_from = *f.mismatch_from;
  p.sigmas = f.sigmas.value_or(2.0);
  p.opt.plants = identified_plants(id.theta, id.std_error, p.sigmas);
}

TunePlan plan_search(const TuneFlags& f) {
  if (!f.config) throw UsageError("--config: expected a configuration file (--config FILE)");
  if (!f.grid) throw UsageError("--grid: expected the gains to search, e.g. --grid \"Ko=4:16:4\"");
  TunePlan p;
  p.base = *load_config_or_throw(*f.config);
  if (f.controller && !parse_controller_kind(f.controller->c_str(), p.base.controller.type)) {
    throw UsageError("--controller: expected " + controller_names(" or ") + ", got '" +
                     *f.controller + "'");
  }
  p.kind = p.base.controller.type;
  p.lhs = f.samples.has_value();
  if (f.seed && !p.lhs) throw UsageError("--seed: only with --samples N");
  p.space = parse_gain_space(*f.grid, p.kind, p.lhs, p.base.loop.period_s);
  if (p.lhs) {
    p.seed = static_cast<std::uint64_t>(f.seed.value_or(1));
    p.points = latin_hypercube(p.space, static_cast<int>(*f.samples), p.seed);
  } else {
    p.points = grid_points(p.space);
  }
  p.opt.sim.duration_s = f.duration_s.value_or(10.0);
  p.opt.sim.settle_s = f.settle_s.value_or(kDefaultSettleS);
  if (p.opt.sim.settle_s >= p.opt.sim.duration_s) {
    throw UsageError("--settle: expected less than --duration");
  }
  p.opt.mismatch = f.mismatch.value_or(0.0);
  plan_identified_plants(f, p);
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  p.opt.jobs = static_cast<unsigned>(f.jobs.value_or(hw));
  p.top = static_cast<std::size_t>(f.top.value_or(10));
  return p;
}

// What a search found.
struct TuneOutcome {
  std::vector<Candidate> cands;
  std::vector<std::size_t> order;    // best first, the rejected last
  std::vector<PlantVariant> plants;  // what each set ran on, the nominal plant first
  std::size_t accepted = 0;
  std::size_t runs = 0;
  double wall = 0.0;     // [s]
  std::string fragment;  // the best gains as YAML; empty if all were rejected
};

// Which plants the fragment's worst case is over: "theta x {1, 0.9, 1.1}" for --mismatch, else
// the fragment's name and -+ K sigma (the labels follow on lines of their own).
std::string plants_summary(const TunePlan& p) {
  if (p.mismatch_from.empty()) {
    std::string scale_list;
    for (const double sc : plant_scales(p.opt.mismatch))
      scale_list += (scale_list.empty() ? "" : ", ") + shortest_text(sc);
    return "theta x {" + scale_list + "}";
  }
  return "identified theta of " + p.mismatch_from + " -+ " + shortest_text(p.sigmas) + " sigma";
}

std::string best_fragment(const TunePlan& p, const TuneOutcome& r, const std::string& cfg_path) {
  const Candidate& best = r.cands[r.order[0]];
  ControllerConfig c = p.base.controller;
  apply_gains(p.space, best.point, c);
  const std::string summary = plants_summary(p);
  // Room for the two paths (the config's, the fragment's in the summary) and the numbers.
  std::string comment(512 + cfg_path.size() + summary.size(), '\0');
  comment.resize(static_cast<std::size_t>(std::snprintf(
      comment.data(), comment.size(),
      "armctl tune: best of %zu gain sets (%zu accepted) for %s on %s\n"
      "worst-case contour p-p %.6g m over %zu plant(s) (%s), %g s runs, settle %g s",
      r.cands.size(), r.accepted, to_string(p.kind), cfg_path.c_str(), best.worst_pp_m,
      r.plants.size(), summary.c_str(), p.opt.sim.duration_s, p.opt.sim.settle_s)));
  std::string text = comment;
  if (!p.mismatch_from.empty()) {
    text += "\nplants:";
    for (const PlantVariant& plant : r.plants) text += "\n  " + plant.label;
  }
  return gains_fragment(p.kind, c, text);
}

TuneOutcome run_search(const TunePlan& p, bool quiet, const std::string& cfg_path) {
  TuneOutcome r;
  Progress progress(quiet);
  r.cands = run_tune(p.base, p.space, p.points, p.opt,
                     [&](std::size_t d, std::size_t t) { progress(d, t); });
  r.wall = progress.elapsed();
  r.order = rank_candidates(r.cands);
  r.plants = tune_plants(p.base, p.opt);
  r.accepted = static_cast<std::size_t>(std::count_if(
      r.cands.begin(), r.cands.end(), [](const Candidate& c) { return !c.rejected; }));
  r.runs = r.cands.size() * r.plants.size();
  if (r.accepted > 0) r.fragment = best_fragment(p, r, cfg_path);
  return r;
}

void print_json(const TunePlan& p, const TuneOutcome& t, const std::string& cfg_path) {
  const Config& base = p.base;
  const GainSpace& space = p.space;
  const std::vector<Candidate>& cands = t.cands;
  const std::size_t top = p.top;
  Json o{{"config", cfg_path},
         {"controller", to_string(p.kind)},
         {"mode", p.lhs ? "latin-hypercube" : "grid"},
         {"sets", cands.size()},
         {"runs", t.runs},
         {"accepted", t.accepted},
         {"jobs", p.opt.jobs},
         {"wall_s", t.wall},
         {"duration_s", p.opt.sim.duration_s},
         {"settle_s", p.opt.sim.settle_s},
         {"mismatch", p.opt.mismatch}};
  if (p.lhs) o["seed"] = p.seed;
  Json plants = Json::array();
  for (const PlantVariant& plant : t.plants) plants.push_back(plant.label);
  o["plants"] = std::move(plants);
  if (!p.mismatch_from.empty()) {
    o["mismatch_from"] = p.mismatch_from;
    o["sigmas"] = p.sigmas;
  }
  Json ranking = Json::array(), rejected = Json::array();
  std::size_t rank = 0;
  for (const std::size_t i : t.order) {
    const Candidate& c = cands[i];
    if (!c.rejected) {
      if (rank >= top) continue;
      ranking.push_back(Json{{"rank", ++rank},
                             {"index", c.index},
                             {"gains", gains_json(space, base, c.point)},
                             {"worst_pp_m", c.worst_pp_m},
                             {"nominal_pp_m", c.nominal_pp_m},
                             {"worst_rms_m", c.worst_rms_m},
                             {"peak_abs_u_V", c.peak_abs_u_V}});
    } else {
      rejected.push_back(Json{{"index", c.index},
                              {"gains", gains_json(space, base, c.point)},
                              {"reason", c.reason},
                              {"peak_abs_u_V", c.peak_abs_u_V}});
    }
  }
  o["ranking"] = std::move(ranking);
  o["rejected"] = std::move(rejected);
  if (!t.fragment.empty()) o["fragment"] = t.fragment;
  std::cout << json_text(o) << "\n";
}

void print_text(const TunePlan& p, const TuneOutcome& t, const std::string& cfg_path) {
  const std::vector<Candidate>& cands = t.cands;
  const std::size_t top = p.top;
  const std::size_t accepted = t.accepted;
  std::printf(
      "%s, %s: %zu gain sets x %zu plant(s) = %zu runs of %g s on %u thread(s) in "
      "%.2f s\n",
      cfg_path.c_str(), to_string(p.kind), cands.size(), t.plants.size(), t.runs,
      p.opt.sim.duration_s, p.opt.jobs, t.wall);
  if (!p.mismatch_from.empty()) {
    std::printf("plants from %s:", p.mismatch_from.c_str());
    for (std::size_t i = 0; i < t.plants.size(); ++i) {
      std::printf("%s %s", i ? ";" : "", t.plants[i].label.c_str());
    }
    std::printf("\n");
  }
  std::printf(
      "accepted %zu, rejected %zu (saturate the D/A at limits.u_max_V = [%g, %g] V or "
      "fault)\n\n",
      accepted, cands.size() - accepted, p.base.limits.u_max_V(0), p.base.limits.u_max_V(1));
  std::printf("%4s %6s", "rank", "set");
  for (const GainAxis& a : p.space.axes) std::printf(" %9s", a.name.c_str());
  std::printf(" %14s %14s %14s %10s\n", "worst p-p [m]", "nominal p-p", "worst rms [m]",
              "max|u| [V]");
  std::size_t rank = 0;
  for (const std::size_t i : t.order) {
    const Candidate& c = cands[i];
    if (c.rejected || rank >= top) break;
    std::printf("%4zu %6zu", ++rank, c.index);
    for (const double v : c.point) std::printf(" %9.4g", v);
    std::printf(" %14.6f %14.6f %14.6f %10.3f\n", c.worst_pp_m, c.nominal_pp_m, c.worst_rms_m,
                c.peak_abs_u_V);
  }
  if (accepted < cands.size()) {
    std::printf("\nrejected (first %zu):\n", std::min(top, cands.size() - accepted));
    std::size_t shown = 0;
    for (const std::size_t i : t.order) {
      const Candidate& c = cands[i];
      if (!c.rejected || shown >= top) continue;
      ++shown;
      std::printf("  set %zu (", c.index);
      for (std::size_t d = 0; d < c.point.size(); ++d) {
        std::printf("%s%s=%g", d ? " " : "", p.space.axes[d].name.c_str(), c.point[d]);
      }
      std::printf("): %s\n", c.reason.c_str());
    }
  }
}

// The best gains to --out, merged into --merge-into's copy when given.
void write_outputs(const TuneFlags& f, const TunePlan& p, const TuneOutcome& t) {
  if (f.merge_into) {
    const auto gains = parse_fragment(t.fragment, "the best gains");
    const std::string target = read_named_file(*f.merge_into, "--merge-into");
    const std::string merged = merge_gains(target, gains, *f.out);
    write_named_file(*f.out, merged, "--out");
    if (!f.json)
      std::printf("\nwrote %s: %s with the best gains\n", f.out->c_str(), f.merge_into->c_str());
    const ConfigResult mc = parse_config(merged, *f.out);
    if (mc.config && mc.config->controller.type != p.kind && !f.json) {
      std::printf("note: %s runs controller.type %s; the merged gains are for %s\n", f.out->c_str(),
                  to_string(mc.config->controller.type), to_string(p.kind));
    }
  } else if (f.out) {
    write_named_file(*f.out, t.fragment, "--out");
    if (!f.json) std::printf("\nwrote %s\n", f.out->c_str());
  }
  if (!f.json && !f.merge_into) std::printf("\n%s", t.fragment.c_str());
}

int tune_command(const TuneFlags& f) {
  if (f.merge_into && !f.out) {
    throw UsageError(
        "--merge-into: also give --out NEW.yaml (the merged copy; FILE is not "
        "changed)");
  }
  if (f.fragment) return merge_fragment(f);
  const TunePlan p = plan_search(f);
  const TuneOutcome t = run_search(p, f.quiet, *f.config);
  if (f.json) {
    print_json(p, t, *f.config);
  } else {
    print_text(p, t, *f.config);
  }
  if (t.accepted == 0) {
    std::fprintf(stderr, "armctl tune: every gain set was rejected; no fragment written\n");
    return 1;
  }
  write_outputs(f, p, t);
  return 0;
}

}  // namespace

cli::Command add_tune_command(CLI::App& parent) {
  auto f = std::make_shared<TuneFlags>();
  CLI::App* app = parent.add_subcommand(
      "tune",
      "Searches gains offline on the simulated plant (a grid or a Latin hypercube), "
      "ranked by the worst contouring error over plants with theta mismatch");
  cli::text(*app, "--config", f->config, "the configuration file", "FILE");
  cli::text(*app, "--controller", f->controller, controller_names(" | ") + " (default: the file's)",
            "NAME");
  cli::text(*app, "--grid", f->grid, "the gains to search, e.g. \"Ko=4:16:4,Ki=2:16:4\"", "SPEC");
  cli::integer(*app, "--samples", f->samples,
               "a Latin hypercube of N sets within the grid's bounds instead of the grid", 1,
               static_cast<long long>(kMaxTunePoints));
  cli::integer(*app, "--seed", f->seed, "the hypercube's seed (default 1)", 0, 1LL << 62);
  cli::integer(*app, "--jobs", f->jobs, "threads (default: one per CPU)", 1, 1024);
  cli::integer(*app, "--top", f->top, "sets shown (default 10)", 1, 1000000);
  app->add_option_function<std::string>(
         "--mismatch", [f](const std::string& v) { f->mismatch = std::stod(v); },
         "also rate each set on plants with theta x (1 -+ M)")
      ->check(CLI::Validator(
          [](std::string& v) -> std::string {
            double m = -1.0;
            if (tuning_text::parse_double(v, m) && m >= 0.0 && m < 1.0) return "";
            return "expected a fraction in [0, 1), e.g. 0.1, got '" + v + "'";
          },
          "", ""))
      ->type_name("M");
  cli::text(*app, "--mismatch-from", f->mismatch_from,
            "rate each set on the identified theta of this fragment (armctl identify fit) and "
            "on its corners at -+ K standard errors, instead of --mismatch",
            "theta.yaml");
  cli::number(*app, "--sigmas", f->sigmas,
              "the corners' distance from the identified theta (default 2)",
              cli::Unit{"standard errors", "K"});
  cli::number(*app, "--duration", f->duration_s, "each run's length (default 10 s)", cli::kSeconds);
  cli::number(*app, "--settle", f->settle_s, "time left out at the start (default 2 s)",
              cli::kSeconds, true);
  cli::text(*app, "--out", f->out, "write the best gains (a YAML fragment) here", "best.yaml");
  cli::text(*app, "--merge-into", f->merge_into,
            "write --out as a copy of FILE with the best gains merged in", "FILE");
  cli::text(*app, "--fragment", f->fragment,
            "merge this earlier fragment (with --merge-into and --out) instead of searching",
            "best.yaml");
  cli::flag(*app, "--json", f->json, "print one JSON object");
  cli::flag(*app, "--quiet", f->quiet, "no progress on stderr");
  return {app, [f] {
            try {
              return tune_command(*f);
            } catch (const TuneError& e) {
              throw UsageError(e.what());
            }
          }};
}

}  // namespace armctl
