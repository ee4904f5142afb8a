// armctl-plant-emulator: the simulated arm behind a comedi_test device (hal/comedi/
// plant_emulator.h), paced on CLOCK_MONOTONIC until a signal or --duration.
#include <sched.h>

#include <cstdio>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "base/guarded_main.h"
#include "base/stop_signals.h"
#include "cli/cli.h"
#include "config/config.h"
#include "config/output_file.h"
#include "hal/comedi/comedi_device.h"
#include "hal/comedi/plant_emulator.h"
#include "hal/sim/sim_config.h"

namespace {

struct EmulatorFlags {
  std::optional<std::string> config, device, base_codes, ready_file;
  std::optional<double> duration_s;
  std::optional<long long> encoder_subdevice, priority, max_catch_up;
};

armctl::comedi::PlantEmulator make_emulator(const armctl::Config& cfg,
                                            std::unique_ptr<armctl::comedi::ComediDevice> dev,
                                            const EmulatorFlags& f) {
  armctl::comedi::PlantEmulatorOptions options;
  if (f.encoder_subdevice) options.encoder_subdevice = static_cast<unsigned>(*f.encoder_subdevice);
  options.base_codes = f.base_codes;
  try {
    return {cfg.hal.comedi, armctl::sim_plant_params(cfg.plant, cfg.loop.period_s),
            cfg.loop.period_s, std::move(dev), options};
  } catch (const std::invalid_argument& e) {
    throw armctl::UsageError(e.what());
  }
}

int run(const EmulatorFlags& f) {
  const auto loaded = armctl::load_config_or_print(*f.config);
  if (!loaded) return 2;
  const armctl::Config& cfg = *loaded;
  const std::string device = f.device.value_or(cfg.hal.comedi.device);
  std::string reason;
  auto dev = armctl::comedi::open_libcomedi(device, reason);
  if (!dev) {
    std::fprintf(stderr, "armctl-plant-emulator: %s\n",
                 armctl::comedi::open_error_message(device, reason, armctl::comedi::Board::kGeneric)
                     .c_str());
    return 1;
  }
  armctl::comedi::PlantEmulator emulator = make_emulator(cfg, std::move(dev), f);
  if (f.priority) {
    sched_param sp{};
    sp.sched_priority = static_cast<int>(*f.priority);
    if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
      std::perror("armctl-plant-emulator: SCHED_FIFO (going on without)");
    }
  }
  if (!emulator.encode_counts()) {
    std::fprintf(stderr, "armctl-plant-emulator: writing encoder codes failed: %s\n",
                 emulator.error_text());
    return 1;
  }
  if (f.ready_file) {
    if (const auto e = armctl::write_file(*f.ready_file, "")) {
      std::fprintf(stderr, "armctl-plant-emulator: --ready-file %s\n", e->c_str());
    }
  }
  emulator.print_start(device);
  const armctl::StopSignals stop(armctl::StopSignals::AtEnd::kKeepBlocked);
  emulator.run(f.duration_s.value_or(0.0), f.max_catch_up.value_or(20),
               [&stop] { return stop.take() != 0; });
  emulator.print_end();
  return emulator.io_errors() == 0 ? 0 : 1;
}

int program(int argc, char** argv) {
  namespace cli = armctl::cli;
  CLI::App app(
      "armctl-plant-emulator: the simulated arm behind a comedi_test device. Reads the daemon's "
      "D/A codes back from hal.comedi.dacs, integrates the plant, and writes encoder codes "
      "(base + counts, wrapped) to AO channel k of --encoder-subdevice for each encoder on AI "
      "channel k. After a late wake-up the plant is stepped through the elapsed periods, at "
      "most --max-catch-up at once: beyond that its time lags, so that a stalled VM shows the "
      "daemon a slower arm rather than a jump.",
      "armctl-plant-emulator");
  EmulatorFlags f;
  cli::text(app, "--config", f.config, "the daemon's configuration file", "FILE")->required();
  cli::text(app, "--device", f.device, "the Comedi device (default: hal.comedi.device)", "DEV");
  cli::number(app, "--duration", f.duration_s, "exit after this long (default: until a signal)",
              cli::kSeconds);
  cli::text(app, "--base-codes", f.base_codes,
            "the encoders' codes at count 0 (default 65530,3: near the wrap)", "A,B");
  cli::integer(app, "--encoder-subdevice", f.encoder_subdevice,
               "the AO subdevice of the encoder codes (default: the D/As')", 0, 255);
  cli::integer(app, "--priority", f.priority, "run at this SCHED_FIFO priority", 1, 99);
  cli::text(app, "--ready-file", f.ready_file, "created once the first codes are written", "PATH");
  cli::integer(app, "--max-catch-up", f.max_catch_up,
               "periods stepped at once after a late wake-up (default 20)", 1, 100000);
  return cli::run(
      app, std::vector<std::string>(argv + 1, argv + argc), "armctl-plant-emulator",
      [&] { return run(f); }, 1);
}

}  // namespace

int main(int argc, char** argv) {
  return armctl::guarded_main("armctl-plant-emulator", [&] { return program(argc, argv); });
}
