#include "programs/cli.h"

#include <cmath>

#include "config/config.h"

namespace armctl {

std::shared_ptr<const Config> load_config_or_throw(const std::string& path) {
  ConfigResult r = load_config(path);
  if (!r.config) {
    std::string all;
    for (const auto& e : r.errors) all += (all.empty() ? "" : "\n") + e;
    throw UsageError(all);
  }
  return r.config;
}

Args::Args(const std::vector<std::string>& argv, const std::set<std::string>& value_flags,
           const std::set<std::string>& switch_flags, std::size_t max_positional) {
  for (std::size_t i = 0; i < argv.size(); ++i) {
    const std::string& a = argv[i];
    if (a.rfind("--", 0) == 0) {
      std::string name = a, value;
      const auto eq = a.find('=');
      const bool inline_value = eq != std::string::npos;
      if (inline_value) {
        name = a.substr(0, eq);
        value = a.substr(eq + 1);
      }
      if (value_flags.count(name)) {
        if (!inline_value) {
          if (i + 1 >= argv.size()) throw UsageError(name + ": expected a value after the flag");
          value = argv[++i];
        }
        values_[name] = value;
      } else if (switch_flags.count(name) && !inline_value) {
        values_[name] = "";
      } else {
        throw UsageError(a + ": unknown option");
      }
    } else {
      if (positional_.size() >= max_positional) throw UsageError(a + ": unexpected argument");
      positional_.push_back(a);
    }
  }
}

std::optional<std::string> Args::get(const std::string& flag) const {
  const auto it = values_.find(flag);
  if (it == values_.end()) return std::nullopt;
  return it->second;
}

std::optional<double> Args::positive(const std::string& flag, bool allow_zero,
                                     const char* unit) const {
  const auto v = get(flag);
  if (!v) return std::nullopt;
  // Decimal only: strtod would also read "0x10" (16), "inf" and "nan".
  const bool decimal = !v->empty() && v->find_first_not_of("0123456789.eE+-") == std::string::npos;
  try {
    std::size_t used = 0;
    const double d = decimal ? std::stod(*v, &used) : -1.0;
    if (decimal && used == v->size() && std::isfinite(d) && (d > 0.0 || (allow_zero && d == 0.0)))
      return d;
  } catch (const std::exception&) {
  }
  throw UsageError(flag + ": expected a " + (allow_zero ? "non-negative" : "positive") +
                   " number of " + unit + ", got '" + *v + "'");
}

std::optional<long long> Args::integer(const std::string& flag, long long lo, long long hi) const {
  const auto v = get(flag);
  if (!v) return std::nullopt;
  try {
    std::size_t used = 0;
    const long long n = std::stoll(*v, &used, 10);
    if (used == v->size() && n >= lo && n <= hi) return n;
  } catch (const std::exception&) {
  }
  throw UsageError(flag + ": expected an integer in [" + std::to_string(lo) + ", " +
                   std::to_string(hi) + "], got '" + *v + "'");
}

}  // namespace armctl
