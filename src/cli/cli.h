// Command-line parsing for every program, on CLI11: each flag is defined once (name, help,
// what it accepts, its unit), --help is generated, and every mistake is one line on stderr that
// names the flag and what was expected, with exit status 2.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli/errors.h"

namespace armctl {

struct Config;
// Loads and validates a configuration file; every error of the file, one per line, in a
// UsageError (exit status 2). trajectory_file: a file whose trajectory: section runs instead of
// the configuration's own (as `armctl start --trajectory` does); "": none.
[[nodiscard]] std::shared_ptr<const Config> load_config_or_throw(
    const std::string& path, const std::string& trajectory_file = "");

// Loads a configuration file for the program's own use: null, with every error of the file on
// stderr one a line (the program then exits 2), if it does not load.
[[nodiscard]] std::shared_ptr<const Config> load_config_or_print(const std::string& path);

// A file named on the command line, read whole (a regular file of at most kMaxConfigBytes,
// config/input_file.h), or a UsageError naming `flag` and why not.
[[nodiscard]] std::string read_named_file(const std::string& path, const char* flag);
// text written to path, or a UsageError naming `flag`.
void write_named_file(const std::string& path, const std::string& text, const char* flag);

namespace cli {

// What a number measures, for its help ("--duration S") and its error ("a positive number of
// seconds").
struct Unit {
  const char* noun;       // "seconds", "volts", "Hz"
  const char* type_name;  // "S", "V", "HZ"
};
inline constexpr Unit kSeconds{"seconds", "S"};
inline constexpr Unit kVolts{"volts", "V"};
inline constexpr Unit kHertz{"Hz", "HZ"};

// A finite decimal number > 0 (>= 0 with allow_zero) into out; hexadecimal, inf and nan are
// refused ("--duration: expected a positive number of seconds, got '0x10'").
CLI::Option* number(CLI::App& app, const std::string& name, std::optional<double>& out,
                    const std::string& help, Unit unit, bool allow_zero = false);
// A decimal integer in [lo, hi] into out.
CLI::Option* integer(CLI::App& app, const std::string& name, std::optional<long long>& out,
                     const std::string& help, long long lo, long long hi);
// Any text into out (a path, a list the command splits itself).
CLI::Option* text(CLI::App& app, const std::string& name, std::optional<std::string>& out,
                  const std::string& help, const std::string& type_name = "TEXT");
// A positional argument parsed after CLI11: an integer 0..hi, decimal or hexadecimal (0x1fff,
// as codes often are), or a UsageError "WHAT: expected an integer 0..HI, got TEXT".
[[nodiscard]] unsigned unsigned_argument(const std::string& what, const std::string& text,
                                         unsigned long hi);
// A switch.
CLI::Option* flag(CLI::App& app, const std::string& name, bool& out, const std::string& help);

// A subcommand and what runs it once the line is parsed (its flags are bound to state the
// function holds).
struct Command {
  CLI::App* app;
  std::function<int()> run;
};

// Parses args (without the program's name) into app, then runs body. --help prints the help of
// the (sub)command and returns 0. A CLI11 error or a UsageError prints "PROGRAM[ SUB]: message"
// on stderr and returns 2; another exception "PROGRAM[ SUB]: message" and returns
// other_error_status.
int run(CLI::App& app, const std::vector<std::string>& args, const std::string& program,
        const std::function<int()>& body, int other_error_status = 2);

}  // namespace cli
}  // namespace armctl
