// Command-line parsing shared by armctl and armctld: flags are --name VALUE or --name; every
// mistake becomes a UsageError whose text names the flag and what was expected (exit status 2).
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace armctl {

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Config;
// Loads and validates a configuration file; every error of the file, one per line, in a
// UsageError (exit status 2).
[[nodiscard]] std::shared_ptr<const Config> load_config_or_throw(const std::string& path);

class Args {
 public:
  // value_flags take a value; switch_flags do not. Anything else is a UsageError.
  Args(const std::vector<std::string>& argv, const std::set<std::string>& value_flags,
       const std::set<std::string>& switch_flags, std::size_t max_positional = 0);
  [[nodiscard]] bool has(const std::string& flag) const { return values_.count(flag) != 0; }
  [[nodiscard]] std::optional<std::string> get(const std::string& flag) const;
  // A finite decimal number > 0 (or >= 0 with allow_zero), else UsageError naming the flag
  // and what it measures (unit: "seconds", "Hz"). Hexadecimal, inf and nan are refused.
  [[nodiscard]] std::optional<double> positive(const std::string& flag, bool allow_zero = false,
                                               const char* unit = "seconds") const;
  [[nodiscard]] std::optional<long long> integer(const std::string& flag, long long lo,
                                                 long long hi) const;
  [[nodiscard]] const std::vector<std::string>& positional() const { return positional_; }

 private:
  std::map<std::string, std::string> values_;
  std::vector<std::string> positional_;
};

}  // namespace armctl
