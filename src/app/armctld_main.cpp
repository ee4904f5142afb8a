// armctld: the real-time control daemon.
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "app/common/cli.h"
#include "app/daemon/daemon.h"
#include "config/config.h"

namespace {

void usage(std::FILE* f) {
  std::fputs(
      "usage: armctld --config FILE [--duration S] [--summary FILE.json] [--telemetry FILE.csv]\n"
      "               [--live]\n"
      "       armctld --check-config FILE\n",
      f);
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> args_in(argv + 1, argv + argc);
  try {
    const armctl::Args args(args_in,
                            {"--config", "--duration", "--summary", "--telemetry", "--check-config"},
                            {"--live", "--help"});
    if (args.has("--help")) {
      usage(stdout);
      return 0;
    }
    if (const auto file = args.get("--check-config")) {
      const armctl::ConfigResult r = armctl::load_config(*file);
      for (const auto& e : r.errors) std::fprintf(stderr, "%s\n", e.c_str());
      if (!r.config) return 2;
      std::printf("%s: ok (hash %s)\n", file->c_str(), r.config->hash.c_str());
      return 0;
    }
    armctl::DaemonOptions opts;
    const auto config = args.get("--config");
    if (!config) throw armctl::UsageError("--config: expected a configuration file");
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
