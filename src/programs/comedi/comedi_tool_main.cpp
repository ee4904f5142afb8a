// armctl-comedi: small, direct tools for the Comedi side of the rig and its tests.
//   info DEVICE                      subdevices, types, channels, maxdata, ranges
//   read DEVICE SUBDEV CHAN [RANGE]  one INSN_READ; prints the raw code
//   write DEVICE SUBDEV CHAN CODE [RANGE]
//   watch --config FILE [--seconds S] [--hz N]
//       the backend exactly as the daemon builds it (same set-up, counters preloaded on the
//       s626, D/As at 0 V, amplifier disabled): prints raw codes, unwrapped counts and q [deg].
//       For wiring checks and counts-per-revolution checks with the daemon stopped.

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "base/guarded_main.h"
#include "base/monotonic_clock.h"
#include "base/stop_signals.h"
#include "cli/cli.h"
#include "config/config.h"
#include "hal/comedi/comedi_codec.h"
#include "hal/comedi/comedi_device.h"
#include "hal/comedi/comedi_hal.h"
#include "hal/comedi/comedi_probe.h"

namespace {

using armctl::comedi::Sample;

int info(const std::string& device) {
  std::fputs(
      armctl::comedi::describe_device(*armctl::comedi::open_any_board(device), device).c_str(),
      stdout);
  return 0;
}

// read DEVICE SUBDEV CHAN [RANGE] / write DEVICE SUBDEV CHAN CODE [RANGE]. Numbers may be
// hexadecimal (0x1fff), as codes often are.
struct ChannelArgs {
  std::string device, subdev, chan, code;
  std::optional<std::string> range;
};

int read_write(const ChannelArgs& a, bool write) {
  auto dev = armctl::comedi::open_any_board(a.device);
  const unsigned subdev = armctl::cli::unsigned_argument("SUBDEV", a.subdev, 255);
  const unsigned chan = armctl::cli::unsigned_argument("CHAN", a.chan, 65535);
  const unsigned range = a.range ? armctl::cli::unsigned_argument("RANGE", *a.range, 255) : 0;
  Sample data = write ? armctl::cli::unsigned_argument("CODE", a.code, 0xffffffffu) : 0;
  if (!armctl::comedi::single_insn(*dev, write, subdev, chan, range, data)) {
    std::fprintf(stderr, "armctl-comedi: %s subdevice %u channel %u: %s\n",
                 write ? "write" : "read", subdev, chan, dev->error_text());
    return 1;
  }
  if (!write) std::printf("%u\n", data);
  return 0;
}

struct WatchFlags {
  std::optional<std::string> config;
  std::optional<double> seconds, hz;
};

int watch(const WatchFlags& f) {
  const auto config = armctl::load_config_or_print(*f.config);
  if (!config) return 2;
  const double seconds = f.seconds.value_or(0.0);
  const double hz = f.hz.value_or(10.0);
  auto hal = armctl::comedi::make_comedi_hal(config->hal.comedi);
  const armctl::StopSignals stop(armctl::StopSignals::AtEnd::kKeepBlocked);
  std::printf(
      "# t [s]  raw1 raw2  counts1 counts2  q1 q2 [deg]   (D/A at 0 V, enable low; "
      "Ctrl-C ends)\n");
  const std::int64_t start_ns = armctl::monotonic_ns();
  int status = 0;
  for (;;) {
    armctl::HalReading m;
    if (hal->read(m) != armctl::HalStatus::kOk) {
      std::fprintf(stderr, "armctl-comedi: %s\n", hal->last_error());
      status = 1;
      break;
    }
    const double t = static_cast<double>(armctl::monotonic_ns() - start_ns) * 1e-9;
    std::printf("%8.2f  %u %u  %lld %lld  %.3f %.3f\n", t, hal->raw_counts()[0],
                hal->raw_counts()[1], static_cast<long long>(m.counts[0]),
                static_cast<long long>(m.counts[1]), m.q(0) * 180.0 / M_PI, m.q(1) * 180.0 / M_PI);
    std::fflush(stdout);
    if (seconds > 0.0 && t >= seconds) break;
    if (stop.wait(std::chrono::nanoseconds(std::llround(1e9 / hz))) != 0) break;
  }
  hal->close();
  return status;
}

int program(int argc, char** argv) {
  namespace cli = armctl::cli;
  CLI::App app("armctl-comedi: direct tools for the Comedi side of the rig and its tests.",
               "armctl-comedi");
  app.require_subcommand(1);
  std::string info_device;
  CLI::App* info_cmd =
      app.add_subcommand("info", "subdevices, types, channels, maxdata and ranges of DEVICE");
  info_cmd->add_option("device", info_device, "the Comedi device")->required()->type_name("DEVICE");
  ChannelArgs rd, wr;
  CLI::App* read_cmd = app.add_subcommand("read", "one INSN_READ; prints the raw code");
  CLI::App* write_cmd = app.add_subcommand("write", "one INSN_WRITE of CODE");
  for (auto [cmd, a] : {std::pair{read_cmd, &rd}, std::pair{write_cmd, &wr}}) {
    cmd->add_option("device", a->device, "the Comedi device")->required()->type_name("DEVICE");
    cmd->add_option("subdev", a->subdev, "the subdevice")->required()->type_name("SUBDEV");
    cmd->add_option("chan", a->chan, "the channel")->required()->type_name("CHAN");
    if (cmd == write_cmd) {
      cmd->add_option("code", a->code, "the code to write")->required()->type_name("CODE");
    }
    cli::text(*cmd, "range", a->range, "the range index (default 0)", "RANGE");
  }
  WatchFlags w;
  CLI::App* watch_cmd = app.add_subcommand(
      "watch",
      "the backend exactly as the daemon builds it (counters preloaded on the s626, D/As at "
      "0 V, amplifier disabled): prints raw codes, unwrapped counts and q [deg]; for wiring and "
      "counts-per-revolution checks with the daemon stopped");
  cli::text(*watch_cmd, "--config", w.config, "the daemon's configuration file", "FILE")
      ->required();
  cli::number(*watch_cmd, "--seconds", w.seconds, "stop after this long (default: Ctrl-C)",
              cli::kSeconds);
  cli::number(*watch_cmd, "--hz", w.hz, "lines per second (default 10)", cli::kHertz);
  return cli::run(
      app, std::vector<std::string>(argv + 1, argv + argc), "armctl-comedi",
      [&] {
        if (info_cmd->parsed()) return info(info_device);
        if (read_cmd->parsed()) return read_write(rd, false);
        if (write_cmd->parsed()) return read_write(wr, true);
        return watch(w);
      },
      1);
}

}  // namespace

int main(int argc, char** argv) {
  return armctl::guarded_main("armctl-comedi", [&] { return program(argc, argv); });
}
