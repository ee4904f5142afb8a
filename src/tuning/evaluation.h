// Evaluating gain sets on the simulated rig: each point on a list of plants (the nominal one and,
// with a mismatch, plants whose theta is scaled, or an identified theta and its corners at
// -+ k standard errors); rejection (saturation, fault) and ranking by the worst plant.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "config/config.h"
#include "runtime/offline_sim.h"
#include "tuning/gain_space.h"

namespace armctl {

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

// One plant a gain set runs on: the simulated arm's theta (plant.theta; the controllers keep the
// configuration's model.theta) and its name in the reports and rejection reasons.
struct PlantVariant {
  std::string label;  // "nominal plant", "plant theta x 1.1", "identified theta + 2 sigma"
  ThetaVector theta{};
};

struct TuneOptions {
  SimulationOptions sim;  // duration and settle (no telemetry)
  double mismatch = 0.0;  // plants: theta x 1, and x (1 - m), x (1 + m) when m > 0
  // These plants instead when not empty, the first being the nominal one (identified_plants()).
  std::vector<PlantVariant> plants;
  unsigned jobs = 1;
};

struct Candidate {
  std::size_t index = 0;  // position in the grid / sample order
  std::vector<double> point;
  std::vector<Evaluation> plants;  // in the order of tune_plants()
  double nominal_pp_m = 0.0, worst_pp_m = 0.0, worst_rms_m = 0.0;
  double peak_abs_u_V = 0.0;  // max over plants and joints, whole run
  bool rejected = false;
  std::string reason;  // why it was rejected
};

[[nodiscard]] std::vector<double> plant_scales(double mismatch);
// "nominal plant" or "plant theta x 1.1", as rejection reasons name a plant.
[[nodiscard]] std::string plant_label(double scale);
// theta scaled by each of plant_scales(mismatch), labelled by plant_label().
[[nodiscard]] std::vector<PlantVariant> scaled_plants(const ThetaVector& theta, double mismatch);

// Below this a corner's parameter is raised to it [Table 1 units]: the plant needs positive
// masses and frictions, and theta - 2 sigma of a poorly excited parameter may not be.
inline constexpr double kPlantThetaFloor = 1e-6;
// The plants of an identified theta with one standard error per parameter (sigma, same units),
// at k sigma: theta ("identified theta"), theta + k sigma and theta - k sigma on every parameter,
// and the two mixed corners, + k sigma on the inertia terms theta_1..6 with - k sigma on the
// friction terms theta_7..12 and the opposite (a heavier arm with less friction to damp it, a
// lighter one with more: what a uniform scaling of theta never gives). A parameter below
// kPlantThetaFloor is clamped to it and the label says which.
[[nodiscard]] std::vector<PlantVariant> identified_plants(const ThetaVector& theta,
                                                          const ThetaVector& sigma, double k);
// What run_tune evaluates: opt.plants, else scaled_plants(base.plant.theta, opt.mismatch).
[[nodiscard]] std::vector<PlantVariant> tune_plants(const Config& base, const TuneOptions& opt);

// Evaluates every point (points x plants runs spread over opt.jobs threads); progress(done,
// total) is called from the calling thread while it waits. The result is in point order.
[[nodiscard]] std::vector<Candidate> run_tune(
    const Config& base, const GainSpace& space, const std::vector<std::vector<double>>& points,
    const TuneOptions& opt,
    const std::function<void(std::size_t done, std::size_t total)>& progress = {});

// Accepted candidates by worst-case p-p (ties: index), then the rejected ones by index.
[[nodiscard]] std::vector<std::size_t> rank_candidates(const std::vector<Candidate>& c);

}  // namespace armctl
