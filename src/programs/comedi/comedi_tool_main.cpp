// armctl-comedi: small, direct tools for the Comedi side of the rig and its tests.
//   info DEVICE                      subdevices, types, channels, maxdata, ranges
//   read DEVICE SUBDEV CHAN [RANGE]  one INSN_READ; prints the raw code
//   write DEVICE SUBDEV CHAN CODE [RANGE]
//   watch --config FILE [--seconds S] [--hz N]
//       the backend exactly as the daemon builds it (same set-up, counters preloaded on the
//       s626, D/As at 0 V, amplifier disabled): prints raw codes, unwrapped counts and q [deg].
//       For wiring checks and counts-per-revolution checks with the daemon stopped.
#include <time.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "cli/cli.h"
#include "config/config.h"
#include "hal/comedi/comedi_codec.h"
#include "hal/comedi/comedi_device.h"
#include "hal/comedi/comedi_hal.h"

namespace {

using armctl::comedi::Insn;
using armctl::comedi::Sample;

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

unsigned number(const std::string& what, const std::string& s, unsigned long hi) {
  char* end = nullptr;
  const unsigned long v = std::strtoul(s.c_str(), &end, 0);
  if (s.empty() || *end != '\0' || v > hi) {
    throw armctl::UsageError(what + ": expected an integer 0.." + std::to_string(hi) + ", got " +
                             s);
  }
  return static_cast<unsigned>(v);
}

std::unique_ptr<armctl::comedi::ComediDevice> open(const std::string& path) {
  std::string reason;
  auto dev = armctl::comedi::open_libcomedi(path, reason);
  if (!dev) {
    throw armctl::HalError(
        armctl::comedi::open_error_message(path, reason, armctl::comedi::Board::kGeneric));
  }
  return dev;
}

int info(const std::string& device) {
  auto dev = open(device);
  std::printf("%s: driver %s, board %s, %d subdevices\n", device.c_str(),
              dev->driver_name().c_str(), dev->board_name().c_str(), dev->n_subdevices());
  for (int s = 0; s < dev->n_subdevices(); ++s) {
    const auto u = static_cast<unsigned>(s);
    const auto type = dev->subdevice_type(u);
    std::printf("  %d: %s", s, armctl::comedi::describe(type).c_str());
    if (type == armctl::comedi::SubdeviceType::kUnused) {
      std::printf("\n");
      continue;
    }
    std::printf(", %d channels, maxdata 0x%x, ranges", dev->n_channels(u), dev->maxdata(u, 0));
    for (int r = 0; r < dev->n_ranges(u, 0); ++r) {
      if (const auto ri = dev->range(u, 0, static_cast<unsigned>(r))) {
        std::printf(" %d: [%g, %g]%s", r, ri->min, ri->max,
                    ri->unit == armctl::comedi::RangeUnit::kVolt       ? " V"
                    : ri->unit == armctl::comedi::RangeUnit::kMilliamp ? " mA"
                                                                       : "");
      }
    }
    std::printf("\n");
  }
  return 0;
}

// read DEVICE SUBDEV CHAN [RANGE] / write DEVICE SUBDEV CHAN CODE [RANGE]. Numbers may be
// hexadecimal (0x1fff), as codes often are.
struct ChannelArgs {
  std::string device, subdev, chan, code;
  std::optional<std::string> range;
};

int read_write(const ChannelArgs& a, bool write) {
  auto dev = open(a.device);
  const unsigned subdev = number("SUBDEV", a.subdev, 255);
  const unsigned chan = number("CHAN", a.chan, 65535);
  const unsigned range = a.range ? number("RANGE", *a.range, 255) : 0;
  Sample data = write ? number("CODE", a.code, 0xffffffffu) : 0;
  Insn insn{write ? armctl::comedi::kInsnWrite : armctl::comedi::kInsnRead,
            1,
            &data,
            subdev,
            armctl::comedi::chanspec(chan, range),
            {}};
  if (dev->do_insnlist(&insn, 1) != 1) {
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
  const armctl::ConfigResult r = armctl::load_config(*f.config);
  if (!r.config) {
    for (const auto& e : r.errors) std::fprintf(stderr, "%s\n", e.c_str());
    return 2;
  }
  const double seconds = f.seconds.value_or(0.0);
  const double hz = f.hz.value_or(10.0);
  auto hal = armctl::comedi::make_comedi_hal(r.config->hal.comedi);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  std::printf(
      "# t [s]  raw1 raw2  counts1 counts2  q1 q2 [deg]   (D/A at 0 V, enable low; "
      "Ctrl-C ends)\n");
  timespec start{};
  clock_gettime(CLOCK_MONOTONIC, &start);
  int status = 0;
  while (!g_stop) {
    armctl::HalReading m;
    if (hal->read(m) != armctl::HalStatus::kOk) {
      std::fprintf(stderr, "armctl-comedi: %s\n", hal->last_error());
      status = 1;
      break;
    }
    timespec now{};
    clock_gettime(CLOCK_MONOTONIC, &now);
    const double t = static_cast<double>(now.tv_sec - start.tv_sec) +
                     static_cast<double>(now.tv_nsec - start.tv_nsec) * 1e-9;
    std::printf("%8.2f  %u %u  %lld %lld  %.3f %.3f\n", t, hal->raw_counts()[0],
                hal->raw_counts()[1], static_cast<long long>(m.counts[0]),
                static_cast<long long>(m.counts[1]), m.q(0) * 180.0 / M_PI, m.q(1) * 180.0 / M_PI);
    std::fflush(stdout);
    if (seconds > 0.0 && t >= seconds) break;
    const double dt = 1.0 / hz;
    timespec ts{static_cast<time_t>(dt), static_cast<long>((dt - std::floor(dt)) * 1e9)};
    nanosleep(&ts, nullptr);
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

// CLI11 reports bad usage through cli::run; what is left (a failed allocation while the flags
// are defined) ends here instead of in std::terminate.
int main(int argc, char** argv) {
  try {
    return program(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", "armctl-comedi", e.what());
  } catch (...) {
    std::fprintf(stderr, "%s: unknown error\n", "armctl-comedi");
  }
  return 2;
}
