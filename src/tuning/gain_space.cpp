#include "tuning/gain_space.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <string>

#include "config/schema.h"
#include "tuning/errors.h"
#include "tuning/text.h"

namespace armctl {

using tuning_text::parse_double;

const char* gain_section_name(ControllerKind k) { return gain_section(k); }

std::vector<std::string> gain_keys(ControllerKind k) {
  std::vector<std::string> keys;
  const auto add = [&keys](const char* key, const Vec2&) { keys.emplace_back(key); };
  const ControllerConfig defaults;
  if (k == ControllerKind::kSyntheticVelocity) {
    for_each_gain(defaults.synthetic_velocity, add);
  } else {
    for_each_gain(defaults.inverse_dynamics, add);
  }
  return keys;
}

Vec2* gain_ref(ControllerConfig& c, const std::string& section, const std::string& key) {
  Vec2* found = nullptr;
  const auto find = [&](const char* k, Vec2& g) {
    if (key == k) found = &g;
  };
  if (section == gain_section_name(ControllerKind::kSyntheticVelocity)) {
    for_each_gain(c.synthetic_velocity, find);
  } else if (section == gain_section_name(ControllerKind::kInverseDynamics)) {
    for_each_gain(c.inverse_dynamics, find);
  }
  return found;
}

// ---- the search space ------------------------------------------------------------------------

namespace {

// "Kp (or Kp1/Kp2), Ki (or ...)": the names --grid accepts, for its refusal.
std::string valid_names(const std::vector<std::string>& keys) {
  std::string valid;
  for (const auto& k : keys) {
    if (!valid.empty()) valid += ", ";
    valid += k;
    valid += " (or " + k;
    valid += "1/" + k;
    valid += "2)";
  }
  return valid;
}

// The axis's gain and joint from its name (Kp: both joints, Kp1 or Kp2: one), each joint of a
// gain at most once over the whole spec (seen).
void name_axis(GainAxis& axis, const std::vector<std::string>& keys, ControllerKind controller,
               std::set<std::pair<std::string, int>>& seen) {
  for (const std::string& k : keys) {
    if (axis.name == k) axis.key = k, axis.joint = -1;
    if (axis.name == k + "1") axis.key = k, axis.joint = 0;
    if (axis.name == k + "2") axis.key = k, axis.joint = 1;
  }
  if (axis.key.empty()) {
    throw TuneError("--grid: '" + axis.name + "' is not a gain of " + to_string(controller) +
                    "; expected " + valid_names(keys));
  }
  for (const int j : {0, 1}) {
    if ((axis.joint == -1 || axis.joint == j) && !seen.insert({axis.key, j}).second) {
      throw TuneError("--grid: '" + axis.name + "': joint " + std::to_string(j + 1) + " of " +
                      axis.key + " is set twice");
    }
  }
}

// An item's refusal: "--grid: 'ITEM': what".
struct ItemError {
  const std::string& item;
  TuneError operator()(const std::string& what) const {
    std::string msg = "--grid: '" + item;
    msg += "': ";
    msg += what;
    return TuneError(msg);
  }
};

// The axis's values from "lo:hi" (--samples: a range, or one value), "lo:hi:step" or "a|b|c";
// returns every value named, for the range checks.
std::vector<double> axis_values(GainAxis& axis, const std::string& values, bool lhs,
                                const ItemError& bad) {
  const std::vector<std::string> colon = split(values, ':');
  const std::vector<std::string> bar = split(values, '|');
  if (colon.size() > 1 && bar.size() > 1) throw bad("mixes ':' ranges and '|' lists");
  std::vector<double> nums;
  for (const std::string& t : colon.size() > 1 ? colon : bar) {
    double v = 0.0;
    if (!tuning_text::parse_double(t, v)) throw bad("'" + t + "' is not a number");
    nums.push_back(v);
  }
  if (lhs) {
    if (colon.size() == 2) {
      axis.lo = nums[0], axis.hi = nums[1];
      if (!(axis.hi >= axis.lo)) throw bad("expected lo <= hi");
    } else if (colon.size() == 1 && bar.size() == 1) {
      axis.lo = axis.hi = nums[0];
    } else {
      throw bad("with --samples, give a range lo:hi (or one value)");
    }
    return {axis.lo, axis.hi};
  }
  if (colon.size() == 3) {
    const double lo = nums[0], hi = nums[1], step = nums[2];
    if (!(step > 0.0)) throw bad("the step must be positive");
    if (!(hi >= lo)) throw bad("expected lo <= hi");
    const double n = std::floor((hi - lo) / step + 1e-9) + 1.0;
    if (n > static_cast<double>(kMaxTunePoints)) throw bad("too many values");
    for (long k = 0; k < static_cast<long>(n); ++k) {
      axis.values.push_back(lo + static_cast<double>(k) * step);
    }
    return axis.values;
  }
  if (colon.size() == 2) throw bad("expected lo:hi:step (a range without a step needs --samples)");
  if (colon.size() > 3) throw bad("expected lo:hi:step");
  axis.values = nums;
  return nums;
}

// Gains are positive; the filter's A also keeps 0 < A T < 2 (T = period_s [s]).
void check_gain_values(const GainAxis& axis, const std::vector<double>& nums, double period_s,
                       const ItemError& bad) {
  for (const double v : nums) {
    if (!(v > 0.0)) throw bad("gains must be positive");
    if (axis.key == "A" && !(v * period_s < 2.0)) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "A must satisfy 0 < A T < 2, i.e. A < %g 1/s", 2.0 / period_s);
      throw bad(buf);
    }
  }
}

}  // namespace

GainSpace parse_gain_space(const std::string& spec, ControllerKind controller, bool lhs,
                           double period_s) {
  GainSpace space;
  space.controller = controller;
  const std::vector<std::string> keys = gain_keys(controller);
  std::set<std::pair<std::string, int>> seen;
  for (const std::string& raw : split(spec, ',')) {
    const std::string item(trim(raw));
    if (item.empty()) throw TuneError("--grid: empty item in '" + spec + "'");
    const auto eq = item.find('=');
    if (eq == std::string::npos) {
      throw TuneError("--grid: '" + item + "': expected NAME=lo:hi" + (lhs ? "" : ":step") +
                      " or NAME=a|b|c");
    }
    GainAxis axis;
    axis.name = std::string(trim(std::string_view(item).substr(0, eq)));
    name_axis(axis, keys, controller, seen);
    const ItemError bad{item};
    const std::vector<double> nums =
        axis_values(axis, std::string(trim(std::string_view(item).substr(eq + 1))), lhs, bad);
    check_gain_values(axis, nums, period_s, bad);
    space.axes.push_back(axis);
  }
  if (space.axes.empty()) throw TuneError("--grid: expected at least one NAME=values item");
  return space;
}

std::vector<std::vector<double>> grid_points(const GainSpace& space) {
  double total = 1.0;
  for (const GainAxis& a : space.axes) total *= static_cast<double>(a.values.size());
  if (total > static_cast<double>(kMaxTunePoints)) {
    throw TuneError("--grid: " + std::to_string(static_cast<long long>(total)) +
                    " gain sets; at most " + std::to_string(kMaxTunePoints) +
                    " (use --samples N for a Latin hypercube)");
  }
  std::vector<std::vector<double>> points;
  std::vector<std::size_t> idx(space.axes.size(), 0);
  while (true) {
    std::vector<double> p(space.axes.size());
    for (std::size_t d = 0; d < p.size(); ++d) p[d] = space.axes[d].values[idx[d]];
    points.push_back(std::move(p));
    // Odometer: the last axis changes fastest.
    std::size_t d = space.axes.size();
    while (d > 0) {
      --d;
      if (++idx[d] < space.axes[d].values.size()) break;
      idx[d] = 0;
      if (d == 0) return points;
    }
    if (space.axes.empty()) return points;
  }
}

std::vector<std::vector<double>> latin_hypercube(const GainSpace& space, int n,
                                                 std::uint64_t seed) {
  if (n < 1) throw TuneError("--samples: expected at least 1");
  std::mt19937_64 rng(seed);  // its output sequence is fixed by the standard
  const auto uniform = [&rng] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  const auto count = static_cast<std::size_t>(n);
  std::vector<std::vector<double>> points(count, std::vector<double>(space.axes.size()));
  for (std::size_t d = 0; d < space.axes.size(); ++d) {
    std::vector<std::size_t> perm(count);
    for (std::size_t i = 0; i < count; ++i) perm[i] = i;
    for (std::size_t i = count - 1; i > 0; --i) std::swap(perm[i], perm[rng() % (i + 1)]);
    const GainAxis& a = space.axes[d];
    for (std::size_t i = 0; i < count; ++i) {
      const double u = (static_cast<double>(perm[i]) + uniform()) / static_cast<double>(count);
      // Four significant digits: readable in the table and the fragment, which then reproduces
      // the evaluated gains exactly.
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.4g", a.lo + u * (a.hi - a.lo));
      points[i][d] = std::clamp(std::strtod(buf, nullptr), a.lo, a.hi);
    }
  }
  return points;
}

void apply_gains(const GainSpace& space, const std::vector<double>& point, ControllerConfig& c) {
  for (std::size_t d = 0; d < space.axes.size(); ++d) {
    const GainAxis& a = space.axes[d];
    Vec2* v = gain_ref(c, gain_section_name(space.controller), a.key);
    if (a.joint < 0) {
      (*v)(0) = (*v)(1) = point[d];
    } else {
      (*v)(a.joint) = point[d];
    }
  }
}

// ---- evaluation ------------------------------------------------------------------------------

}  // namespace armctl
