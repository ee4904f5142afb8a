// The gain space `armctl tune` searches: the axes of a grid or a Latin hypercube, their points,
// and the gains of a controller by name. Errors are TuneError, naming the item.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "config/config.h"

namespace armctl {

// At most this many gain sets in one search (grid points or samples).
inline constexpr std::size_t kMaxTunePoints = 1000000;

// synthetic_velocity | inverse_dynamics: the YAML section that holds the controller's gains.
[[nodiscard]] const char* gain_section_name(ControllerKind k);
// The controller's gains in file order: Kp, Ki, A, Ko or Kp, Kv.
[[nodiscard]] std::vector<std::string> gain_keys(ControllerKind k);
// The gain `key` of `section` in c; null if there is no such gain.
[[nodiscard]] Vec2* gain_ref(ControllerConfig& c, const std::string& section,
                             const std::string& key);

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
// Throws TuneError naming the item.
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

}  // namespace armctl
