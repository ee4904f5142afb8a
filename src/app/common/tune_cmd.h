// `armctl tune`: searches controller gains on the simulated rig. Every gain set of a grid (or a
// Latin hypercube over ranges) is simulated in parallel on the nominal plant and, with
// --mismatch m, on plants whose theta is scaled by (1 - m) and (1 + m); sets that saturate the
// D/A (|u_i| >= limits.u_max_V_i anywhere in the run) or fault are rejected with the reason, the
// rest are ranked by their worst-case peak-to-peak contouring error (ties: grid order). The best
// set is written as a YAML fragment, or merged into a copy of a configuration for `armctl
// reload`.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "config/config.h"
#include "runtime/offline_sim.h"

namespace armctl {

// One searched gain: `name` as given (Ko, Ko1, Ko2, ...), the YAML key it sets and the joint
// (-1: both joints).
struct GainAxis {
  std::string name;
  std::string key;             // Kp, Ki, A, Ko (synthetic velocity); Kp, Kv (inverse dynamics)
  int joint = -1;              // -1: both, 0 or 1: that joint only
  std::vector<double> values;  // grid mode: the values in order
  double lo = 0.0, hi = 0.0;   // Latin-hypercube mode: the range [lo, hi]
};

struct GainSpace {
  ControllerKind controller = ControllerKind::kSyntheticVelocity;
  std::vector<GainAxis> axes;
};

// Parses "Ko=4:16:4,Ki=2:16:4,A=300|500" (lo:hi:step, a list a|b|c, or one value). With lhs,
// each item is a range lo:hi (or one value, held fixed). period_s bounds A (0 < A T < 2).
// Throws UsageError naming the item.
[[nodiscard]] GainSpace parse_gain_space(const std::string& spec, ControllerKind controller,
                                         bool lhs, double period_s);

// The grid's points, first axis slowest (the order of nested loops in the spec's order).
[[nodiscard]] std::vector<std::vector<double>> grid_points(const GainSpace& space);
// n points of a Latin hypercube over the axes' ranges, rounded to 4 significant digits; the
// same (space, n, seed) gives the same points on every platform (mt19937_64 bits, no library
// distributions).
[[nodiscard]] std::vector<std::vector<double>> latin_hypercube(const GainSpace& space, int n,
                                                               std::uint64_t seed);

// Sets the point's gains in c (the other gains stay as they are).
void apply_gains(const GainSpace& space, const std::vector<double>& point, ControllerConfig& c);

// run_offline() tick for tick (the same ControlCore on the same SimHal), plus what a tuner
// needs and run_offline does not keep: the largest |u_i| over the whole run (the start
// transient included) and the ticks spent at the limit.
struct Evaluation {
  SimulationResult sim;
  Pair peak_abs_u_V{};                             // over every tick [V]
  Pair peak_t_s{};                                 // when each peak occurred [s]
  std::array<std::uint64_t, 2> saturated_ticks{};  // |u_i| >= limits.u_max_V_i - 1e-9
};
[[nodiscard]] Evaluation evaluate_offline(const Config& cfg, const SimulationOptions& opt);

struct TuneOptions {
  SimulationOptions sim;  // duration and settle (no telemetry)
  double mismatch = 0.0;  // plants: theta x 1, and x (1 - m), x (1 + m) when m > 0
  unsigned jobs = 1;
};

struct Candidate {
  std::size_t index = 0;  // position in the grid / sample order
  std::vector<double> point;
  std::vector<Evaluation> plants;  // in the order of plant_scales()
  double nominal_pp_m = 0.0, worst_pp_m = 0.0, worst_rms_m = 0.0;
  double peak_abs_u_V = 0.0;  // max over plants and joints, whole run
  bool rejected = false;
  std::string reason;  // why it was rejected
};

[[nodiscard]] std::vector<double> plant_scales(double mismatch);

// Evaluates every point (points x plants runs spread over opt.jobs threads); progress(done,
// total) is called from the calling thread while it waits. The result is in point order.
[[nodiscard]] std::vector<Candidate> run_tune(
    const Config& base, const GainSpace& space, const std::vector<std::vector<double>>& points,
    const TuneOptions& opt,
    const std::function<void(std::size_t done, std::size_t total)>& progress = {});

// Accepted candidates by worst-case p-p (ties: index), then the rejected ones by index.
[[nodiscard]] std::vector<std::size_t> rank_candidates(const std::vector<Candidate>& c);

// `controller:\n  synthetic_velocity:\n    Kp: [..]\n ...` (all gains of that controller).
[[nodiscard]] std::string gains_fragment(ControllerKind kind, const ControllerConfig& c,
                                         const std::string& comment);

// The gains of a fragment (controller.synthetic_velocity.* and/or controller.inverse_dynamics.*).
struct GainEntry {
  std::string section;  // synthetic_velocity | inverse_dynamics
  std::string key;      // Kp, Ki, A, Ko, Kv
  Vec2 value = Vec2::Zero();
};
// Throws UsageError if the text is not such a fragment.
[[nodiscard]] std::vector<GainEntry> parse_fragment(const std::string& text,
                                                    const std::string& name);
// The configuration text with those gains replaced (comments and layout kept); the result is
// checked with parse_config() and must carry exactly those gains. Throws UsageError otherwise.
[[nodiscard]] std::string merge_gains(const std::string& config_text,
                                      const std::vector<GainEntry>& gains, const std::string& name);

int tune_main(const std::vector<std::string>& args);

}  // namespace armctl
