#include "programs/armctl/tune_cmd.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>
#include <thread>

#include "config/input_file.h"
#include "programs/cli.h"
#include "protocol/json.h"
#include "tuning/evaluation.h"
#include "tuning/gain_space.h"
#include "tuning/gains_yaml.h"
#include "tuning/text.h"
#include "tuning/tune_error.h"

namespace armctl {

namespace {

std::string read_file(const std::string& path, const char* flag) {
  std::string error;
  std::optional<std::string> text = read_input_file(path, kMaxConfigBytes, "file", error);
  if (!text) throw UsageError(std::string(flag) + ": " + error);
  return std::move(*text);
}

void write_file(const std::string& path, const std::string& text, const char* flag) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  f.close();
  if (!f) throw UsageError(std::string(flag) + ": cannot write '" + path + "'");
}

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

std::string gains_json(const GainSpace& space, const Config& base, const std::vector<double>& p) {
  ControllerConfig c = base.controller;
  apply_gains(space, p, c);
  JsonObject o;
  for (const std::string& k : gain_keys(space.controller)) {
    const Vec2* v = gain_ref(c, gain_section_name(space.controller), k);
    o.add_pair(k, (*v)(0), (*v)(1));
  }
  return o.str();
}

int tune_command(const std::vector<std::string>& argv) {
  using tuning_text::num;
  using tuning_text::parse_double;
  const Args args(argv,
                  {"--config", "--controller", "--grid", "--samples", "--seed", "--jobs", "--top",
                   "--mismatch", "--out", "--merge-into", "--fragment", "--duration", "--settle"},
                  {"--json", "--quiet"});
  const auto merge_into = args.get("--merge-into");
  const auto out_path = args.get("--out");
  if (merge_into && !out_path) {
    throw UsageError(
        "--merge-into: also give --out NEW.yaml (the merged copy; FILE is not "
        "changed)");
  }
  if (const auto frag = args.get("--fragment")) {
    // Merge only: an earlier fragment into a configuration.
    if (!merge_into) throw UsageError("--fragment: expected --merge-into FILE --out NEW.yaml");
    if (args.has("--grid")) throw UsageError("--fragment: merges a fragment; leave out --grid");
    const auto gains = parse_fragment(read_file(*frag, "--fragment"), *frag);
    const std::string merged =
        merge_gains(read_file(*merge_into, "--merge-into"), gains, *out_path);
    write_file(*out_path, merged, "--out");
    std::printf("wrote %s: %s with the gains of %s\n", out_path->c_str(), merge_into->c_str(),
                frag->c_str());
    return 0;
  }

  const auto cfg_path = args.get("--config");
  if (!cfg_path) throw UsageError("--config: expected a configuration file (--config FILE)");
  const auto grid = args.get("--grid");
  if (!grid) throw UsageError("--grid: expected the gains to search, e.g. --grid \"Ko=4:16:4\"");
  const auto loaded = load_config_or_throw(*cfg_path);
  Config base = *loaded;
  if (const auto c = args.get("--controller")) {
    if (!parse_controller_kind(c->c_str(), base.controller.type)) {
      throw UsageError("--controller: expected synthetic-velocity or inverse-dynamics, got '" + *c +
                       "'");
    }
  }
  const ControllerKind kind = base.controller.type;
  const bool lhs = args.has("--samples");
  if (args.has("--seed") && !lhs) throw UsageError("--seed: only with --samples N");
  const GainSpace space = parse_gain_space(*grid, kind, lhs, base.loop.period_s);
  std::vector<std::vector<double>> points;
  std::uint64_t seed = 1;
  if (lhs) {
    const long long n = *args.integer("--samples", 1, static_cast<long long>(kMaxTunePoints));
    seed = static_cast<std::uint64_t>(args.integer("--seed", 0, (1LL << 62)).value_or(1));
    points = latin_hypercube(space, static_cast<int>(n), seed);
  } else {
    points = grid_points(space);
  }
  TuneOptions opt;
  opt.sim.duration_s = args.positive("--duration").value_or(10.0);
  opt.sim.settle_s = args.positive("--settle", true).value_or(2.0);
  if (opt.sim.settle_s >= opt.sim.duration_s) {
    throw UsageError("--settle: expected less than --duration");
  }
  if (const auto m = args.get("--mismatch")) {
    double v = -1.0;
    if (!parse_double(*m, v) || !(v >= 0.0 && v < 1.0)) {
      throw UsageError("--mismatch: expected a fraction in [0, 1), e.g. 0.1, got '" + *m + "'");
    }
    opt.mismatch = v;
  }
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  opt.jobs = static_cast<unsigned>(args.integer("--jobs", 1, 1024).value_or(hw));
  const auto top = static_cast<std::size_t>(args.integer("--top", 1, 1000000).value_or(10));
  const bool json = args.has("--json");

  Progress progress(args.has("--quiet"));
  const std::vector<Candidate> cands =
      run_tune(base, space, points, opt, [&](std::size_t d, std::size_t t) { progress(d, t); });
  const double wall = progress.elapsed();
  const std::vector<std::size_t> order = rank_candidates(cands);
  const std::vector<double> scales = plant_scales(opt.mismatch);
  const std::size_t accepted = static_cast<std::size_t>(
      std::count_if(cands.begin(), cands.end(), [](const Candidate& c) { return !c.rejected; }));
  const std::size_t runs = cands.size() * scales.size();

  std::string fragment;
  if (accepted > 0) {
    const Candidate& best = cands[order[0]];
    ControllerConfig c = base.controller;
    apply_gains(space, best.point, c);
    std::string scale_list;
    for (const double sc : scales) scale_list += (scale_list.empty() ? "" : ", ") + num(sc);
    char comment[512];
    std::snprintf(comment, sizeof comment,
                  "armctl tune: best of %zu gain sets (%zu accepted) for %s on %s\n"
                  "worst-case contour p-p %.6g m over %zu plant(s) (theta x {%s}), %g s runs, "
                  "settle %g s",
                  cands.size(), accepted, to_string(kind), cfg_path->c_str(), best.worst_pp_m,
                  scales.size(), scale_list.c_str(), opt.sim.duration_s, opt.sim.settle_s);
    fragment = gains_fragment(kind, c, comment);
  }

  if (json) {
    JsonObject o;
    o.add("config", *cfg_path)
        .add("controller", to_string(kind))
        .add("mode", lhs ? "latin-hypercube" : "grid")
        .add("sets", static_cast<unsigned long long>(cands.size()))
        .add("runs", static_cast<unsigned long long>(runs))
        .add("accepted", static_cast<unsigned long long>(accepted))
        .add("jobs", opt.jobs)
        .add("wall_s", wall)
        .add("duration_s", opt.sim.duration_s)
        .add("settle_s", opt.sim.settle_s)
        .add("mismatch", opt.mismatch);
    if (lhs) o.add("seed", static_cast<unsigned long long>(seed));
    std::string ranking = "[", rejected = "[";
    std::size_t rank = 0, shown_rejected = 0;
    for (const std::size_t i : order) {
      const Candidate& c = cands[i];
      if (!c.rejected) {
        if (rank >= top) continue;
        JsonObject r;
        r.add("rank", static_cast<unsigned long long>(++rank))
            .add("index", static_cast<unsigned long long>(c.index))
            .raw("gains", gains_json(space, base, c.point))
            .add("worst_pp_m", c.worst_pp_m)
            .add("nominal_pp_m", c.nominal_pp_m)
            .add("worst_rms_m", c.worst_rms_m)
            .add("peak_abs_u_V", c.peak_abs_u_V);
        ranking += (rank > 1 ? "," : "") + r.str();
      } else {
        JsonObject r;
        r.add("index", static_cast<unsigned long long>(c.index))
            .raw("gains", gains_json(space, base, c.point))
            .add("reason", c.reason)
            .add("peak_abs_u_V", c.peak_abs_u_V);
        rejected += (shown_rejected++ ? "," : "") + r.str();
      }
    }
    o.raw("ranking", ranking + "]").raw("rejected", rejected + "]");
    if (!fragment.empty()) o.add("fragment", fragment);
    std::cout << o.str() << "\n";
  } else {
    std::printf(
        "%s, %s: %zu gain sets x %zu plant(s) = %zu runs of %g s on %u thread(s) in "
        "%.2f s\n",
        cfg_path->c_str(), to_string(kind), cands.size(), scales.size(), runs, opt.sim.duration_s,
        opt.jobs, wall);
    std::printf(
        "accepted %zu, rejected %zu (saturate the D/A at limits.u_max_V = [%g, %g] V or "
        "fault)\n\n",
        accepted, cands.size() - accepted, base.limits.u_max_V(0), base.limits.u_max_V(1));
    std::printf("%4s %6s", "rank", "set");
    for (const GainAxis& a : space.axes) std::printf(" %9s", a.name.c_str());
    std::printf(" %14s %14s %14s %10s\n", "worst p-p [m]", "nominal p-p", "worst rms [m]",
                "max|u| [V]");
    std::size_t rank = 0;
    for (const std::size_t i : order) {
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
      for (const std::size_t i : order) {
        const Candidate& c = cands[i];
        if (!c.rejected || shown >= top) continue;
        ++shown;
        std::printf("  set %zu (", c.index);
        for (std::size_t d = 0; d < c.point.size(); ++d) {
          std::printf("%s%s=%g", d ? " " : "", space.axes[d].name.c_str(), c.point[d]);
        }
        std::printf("): %s\n", c.reason.c_str());
      }
    }
  }
  if (accepted == 0) {
    std::fprintf(stderr, "armctl tune: every gain set was rejected; no fragment written\n");
    return 1;
  }
  if (merge_into) {
    const auto gains = parse_fragment(fragment, "the best gains");
    const std::string target = read_file(*merge_into, "--merge-into");
    const std::string merged = merge_gains(target, gains, *out_path);
    write_file(*out_path, merged, "--out");
    if (!json)
      std::printf("\nwrote %s: %s with the best gains\n", out_path->c_str(), merge_into->c_str());
    const ConfigResult mc = parse_config(merged, *out_path);
    if (mc.config && mc.config->controller.type != kind && !json) {
      std::printf("note: %s runs controller.type %s; the merged gains are for %s\n",
                  out_path->c_str(), to_string(mc.config->controller.type), to_string(kind));
    }
  } else if (out_path) {
    write_file(*out_path, fragment, "--out");
    if (!json) std::printf("\nwrote %s\n", out_path->c_str());
  }
  if (!json && !merge_into) std::printf("\n%s", fragment.c_str());
  return 0;
}

}  // namespace

int tune_main(const std::vector<std::string>& argv) {
  try {
    return tune_command(argv);
  } catch (const TuneError& e) {
    throw UsageError(e.what());
  }
}

}  // namespace armctl
