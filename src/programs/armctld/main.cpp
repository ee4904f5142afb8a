// armctld: the real-time control daemon.
#include <cstdio>
#include <exception>
#include <optional>
#include <string>
#include <vector>

#include "base/guarded_main.h"
#include "cli/cli.h"
#include "config/config.h"
#include "daemon/backends.h"
#include "daemon/daemon.h"

namespace {

// Opens the configured backend, writes 0 V to every D/A and drops the amplifier enable. The
// service runs this after the daemon has gone (ExecStopPost), because closing a Comedi device
// leaves the last value on the card.
int zero_outputs(const std::string& path) {
  const auto config = armctl::load_config_or_print(path);
  if (!config) return 2;
  try {
    auto hal = armctl::make_hal(*config, armctl::HalUse::kZeroOutputs);
    const armctl::HalStatus z = hal->write_zero();
    const armctl::HalStatus e = hal->set_enable(false);
    if (z != armctl::HalStatus::kOk || e != armctl::HalStatus::kOk) {
      std::fprintf(stderr, "armctld --zero-outputs: %s: %s\n", hal->name(), hal->last_error());
      return 1;
    }
    std::printf("armctld --zero-outputs: %s backend: outputs at 0 V, amplifier disabled\n",
                hal->name());
    return 0;
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "armctld --zero-outputs: %s\n", ex.what());
    return 1;
  }
}

// --check-config FILE: the file's errors, then what it still needs of this host (unless
// --file-only: a config that will run on another host, packaging).
int check_config(const std::string& file, bool file_only) {
  const armctl::ConfigResult r = armctl::load_config(file);
  for (const auto& e : r.errors) std::fprintf(stderr, "%s\n", e.c_str());
  if (!r.config) return 2;
  const std::vector<std::string> host =
      file_only ? std::vector<std::string>{} : armctl::check_on_this_host(*r.config);
  for (const auto& e : host) std::fprintf(stderr, "%s\n", e.c_str());
  if (!host.empty()) return 2;
  std::printf("%s: ok (hash %s)\n", file.c_str(), r.config->hash.c_str());
  return 0;
}

int program(int argc, char** argv) {
  namespace cli = armctl::cli;
  CLI::App app(
      "armctld: the real-time control daemon of the two-link arm (a 1 kHz SCHED_FIFO loop on the "
      "configured backend, controlled through its socket with armctl).",
      "armctld");
  std::optional<std::string> config, check, summary, telemetry;
  std::optional<double> duration_s;
  bool live = false, zero = false, file_only = false;
  cli::text(app, "--config", config, "the configuration file", "FILE");
  cli::number(app, "--duration", duration_s, "exit after this long (default: run until stopped)",
              cli::kSeconds);
  cli::text(app, "--summary", summary, "write the run's summary here at exit", "FILE.json");
  cli::text(app, "--telemetry", telemetry, "telemetry CSV (overrides telemetry.path)", "FILE.csv");
  cli::flag(app, "--live", live, "a status line on stderr every second");
  cli::text(app, "--check-config", check,
            "validate FILE (and what it needs of this host) and exit: 0 valid, 2 not", "FILE");
  cli::flag(app, "--file-only", file_only, "with --check-config: the file alone, not this host");
  cli::flag(app, "--zero-outputs", zero,
            "with --config: 0 V on every D/A and the amplifier disabled, then exit");
  return cli::run(
      app, std::vector<std::string>(argv + 1, argv + argc), "armctld",
      [&] {
        if (check) return check_config(*check, file_only);
        if (!config) throw armctl::UsageError("--config: expected a configuration file");
        if (zero) return zero_outputs(*config);
        armctl::DaemonOptions opts;
        opts.config_path = *config;
        opts.duration_s = duration_s.value_or(0.0);
        opts.summary_path = summary.value_or("");
        opts.telemetry_path = telemetry.value_or("");
        opts.live = live;
        return armctl::run_daemon(opts);
      },
      1);
}

}  // namespace

int main(int argc, char** argv) {
  return armctl::guarded_main("armctld", [&] { return program(argc, argv); });
}
