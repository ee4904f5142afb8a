#include "cli/cli.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <optional>

#include "config/config.h"
#include "config/input_file.h"
#include "config/output_file.h"

namespace armctl {

std::string read_named_file(const std::string& path, const char* flag) {
  std::string error;
  std::optional<std::string> text = read_input_file(path, kMaxConfigBytes, "file", error);
  if (!text) throw UsageError(std::string(flag) + ": " + error);
  return std::move(*text);
}

void write_named_file(const std::string& path, const std::string& text, const char* flag) {
  // Whole or not at all, never through a symlink (config/output_file.h).
  if (const auto e = write_file(path, text)) {
    throw UsageError(std::string(flag) + ": " + *e);
  }
}

std::shared_ptr<const Config> load_config_or_print(const std::string& path) {
  const ConfigResult r = load_config(path);
  if (!r.config) {
    for (const auto& e : r.errors) std::fprintf(stderr, "%s\n", e.c_str());
  }
  return r.config;
}

std::shared_ptr<const Config> load_config_or_throw(const std::string& path,
                                                   const std::string& trajectory_file) {
  std::optional<TrajectoryOverride> trajectory;
  if (!trajectory_file.empty()) {
    std::string error;
    trajectory = read_trajectory_override(trajectory_file, error);
    if (!trajectory) throw UsageError(error);
  }
  ConfigResult r = load_config(path, {}, trajectory ? &*trajectory : nullptr);
  if (!r.config) {
    std::string all;
    for (const auto& e : r.errors) all += (all.empty() ? "" : "\n") + e;
    throw UsageError(all);
  }
  return r.config;
}

namespace cli {

namespace {

// Decimal only: strtod would also read "0x10" (16), "inf" and "nan".
bool decimal_number(const std::string& v, double& out) {
  if (v.empty() || v.find_first_not_of("0123456789.eE+-") != std::string::npos) return false;
  try {
    std::size_t used = 0;
    out = std::stod(v, &used);
    return used == v.size() && std::isfinite(out);
  } catch (const std::exception&) {
    return false;
  }
}

bool decimal_integer(const std::string& v, long long& out) {
  try {
    std::size_t used = 0;
    out = std::stoll(v, &used, 10);
    return used == v.size();
  } catch (const std::exception&) {
    return false;
  }
}

// The name a message is prefixed with: the program and the subcommand that was being parsed.
std::string who(const CLI::App& app, const std::string& program) {
  std::string name = program;
  for (const CLI::App* sub : app.get_subcommands()) name += " " + sub->get_name();
  return name;
}

}  // namespace

CLI::Option* number(CLI::App& app, const std::string& name, std::optional<double>& out,
                    const std::string& help, Unit unit, bool allow_zero) {
  const std::string expected = std::string("expected a ") +
                               (allow_zero ? "non-negative" : "positive") + " number of " +
                               unit.noun + ", got '";
  const CLI::Validator check(
      [expected, allow_zero](std::string& v) -> std::string {
        double d = 0.0;
        if (decimal_number(v, d) && (d > 0.0 || (allow_zero && d == 0.0))) return "";
        return expected + v + "'";
      },
      "", "");
  return app
      .add_option_function<std::string>(
          name,
          [&out](const std::string& v) {
            double d = 0.0;
            (void)decimal_number(v, d);  // checked above
            out = d;
          },
          help)
      ->check(check)
      ->type_name(unit.type_name);
}

CLI::Option* integer(CLI::App& app, const std::string& name, std::optional<long long>& out,
                     const std::string& help, long long lo, long long hi) {
  const CLI::Validator check(
      [lo, hi](std::string& v) -> std::string {
        long long n = 0;
        if (decimal_integer(v, n) && n >= lo && n <= hi) return "";
        return "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
               "], got '" + v + "'";
      },
      "", "");
  return app
      .add_option_function<std::string>(
          name,
          [&out](const std::string& v) {
            long long n = 0;
            (void)decimal_integer(v, n);  // checked above
            out = n;
          },
          help)
      ->check(check)
      ->type_name("N");
}

CLI::Option* text(CLI::App& app, const std::string& name, std::optional<std::string>& out,
                  const std::string& help, const std::string& type_name) {
  return app
      .add_option_function<std::string>(
          name, [&out](const std::string& v) { out = v; }, help)
      ->type_name(type_name);
}

CLI::Option* flag(CLI::App& app, const std::string& name, bool& out, const std::string& help) {
  return app.add_flag(name, out, help);
}

unsigned unsigned_argument(const std::string& what, const std::string& text, unsigned long hi) {
  char* end = nullptr;
  const unsigned long v = std::strtoul(text.c_str(), &end, 0);
  if (text.empty() || *end != '\0' || v > hi) {
    throw UsageError(what + ": expected an integer 0.." + std::to_string(hi) + ", got " + text);
  }
  return static_cast<unsigned>(v);
}

int run(CLI::App& app, const std::vector<std::string>& args, const std::string& program,
        const std::function<int()>& body, int other_error_status) {
  try {
    std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 takes them reversed
    app.parse(reversed);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);  // the help of the subcommand given, on stdout; 0
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "%s: %s\n", who(app, program).c_str(), e.what());
    return 2;
  }
  try {
    return body();
  } catch (const UsageError& e) {
    std::fprintf(stderr, "%s: %s\n", who(app, program).c_str(), e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", who(app, program).c_str(), e.what());
    return other_error_status;
  }
}

}  // namespace cli
}  // namespace armctl
