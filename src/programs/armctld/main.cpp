// armctld: the real-time control daemon.
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "config/config.h"
#include "daemon/backends.h"
#include "daemon/daemon.h"
#include "programs/cli.h"

namespace {

void usage(std::FILE* f) {
  std::fputs(
      "usage: armctld --config FILE [--duration S] [--summary FILE.json] [--telemetry FILE.csv]\n"
      "               [--live]\n"
      "       armctld --check-config FILE [--file-only]\n"
      "       armctld --zero-outputs --config FILE   (0 V on every D/A, amplifier disabled)\n",
      f);
}

// Opens the configured backend, writes 0 V to every D/A and drops the amplifier enable. The
// service runs this after the daemon has gone (ExecStopPost), because closing a Comedi device
// leaves the last value on the card.
int zero_outputs(const std::string& path) {
  const armctl::ConfigResult r = armctl::load_config(path);
  if (!r.config) {
    for (const auto& e : r.errors) std::fprintf(stderr, "%s\n", e.c_str());
    return 2;
  }
  try {
    auto hal = armctl::make_hal(*r.config, armctl::HalUse::kZeroOutputs);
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

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> args_in(argv + 1, argv + argc);
  try {
    const armctl::Args args(
        args_in, {"--config", "--duration", "--summary", "--telemetry", "--check-config"},
        {"--live", "--help", "--zero-outputs", "--file-only"});
    if (args.has("--help")) {
      usage(stdout);
      return 0;
    }
    if (const auto file = args.get("--check-config")) {
      const armctl::ConfigResult r = armctl::load_config(*file);
      for (const auto& e : r.errors) std::fprintf(stderr, "%s\n", e.c_str());
      if (!r.config) return 2;
      // --file-only: the file alone, for a config that will run on another host (packaging).
      const std::vector<std::string> host = args.has("--file-only")
                                                ? std::vector<std::string>{}
                                                : armctl::check_on_this_host(*r.config);
      for (const auto& e : host) std::fprintf(stderr, "%s\n", e.c_str());
      if (!host.empty()) return 2;
      std::printf("%s: ok (hash %s)\n", file->c_str(), r.config->hash.c_str());
      return 0;
    }
    armctl::DaemonOptions opts;
    const auto config = args.get("--config");
    if (!config) throw armctl::UsageError("--config: expected a configuration file");
    if (args.has("--zero-outputs")) return zero_outputs(*config);
    opts.config_path = *config;
    opts.duration_s = args.positive("--duration").value_or(0.0);
    opts.summary_path = args.get("--summary").value_or("");
    opts.telemetry_path = args.get("--telemetry").value_or("");
    opts.live = args.has("--live");
    return armctl::run_daemon(opts);
  } catch (const armctl::UsageError& e) {
    std::fprintf(stderr, "armctld: %s\n", e.what());
    usage(stderr);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "armctld: %s\n", e.what());
    return 1;
  }
}
