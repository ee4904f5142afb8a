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
#include <string>
#include <vector>

#include "config/config.h"
#include "hal/comedi/comedi_codec.h"
#include "hal/comedi/comedi_device.h"
#include "hal/comedi/comedi_hal.h"
#include "programs/cli.h"

namespace {

using armctl::comedi::Insn;
using armctl::comedi::Sample;

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

void usage(std::FILE* f) {
  std::fputs(
      "usage: armctl-comedi info DEVICE\n"
      "       armctl-comedi read DEVICE SUBDEV CHAN [RANGE]\n"
      "       armctl-comedi write DEVICE SUBDEV CHAN CODE [RANGE]\n"
      "       armctl-comedi watch --config FILE [--seconds S] [--hz N]\n",
      f);
}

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

int info(const std::vector<std::string>& a) {
  if (a.size() != 2) throw armctl::UsageError("info: expected DEVICE");
  auto dev = open(a[1]);
  std::printf("%s: driver %s, board %s, %d subdevices\n", a[1].c_str(), dev->driver_name().c_str(),
              dev->board_name().c_str(), dev->n_subdevices());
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

int read_write(const std::vector<std::string>& a, bool write) {
  const std::size_t need = write ? 5 : 4;
  if (a.size() != need && a.size() != need + 1) {
    throw armctl::UsageError(write ? "write: expected DEVICE SUBDEV CHAN CODE [RANGE]"
                                   : "read: expected DEVICE SUBDEV CHAN [RANGE]");
  }
  auto dev = open(a[1]);
  const unsigned subdev = number("SUBDEV", a[2], 255);
  const unsigned chan = number("CHAN", a[3], 65535);
  const unsigned range = a.size() > need ? number("RANGE", a[need], 255) : 0;
  Sample data = write ? number("CODE", a[4], 0xffffffffu) : 0;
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

int watch(const std::vector<std::string>& a) {
  const armctl::Args args(std::vector<std::string>(a.begin() + 1, a.end()),
                          {"--config", "--seconds", "--hz"}, {});
  const auto path = args.get("--config");
  if (!path) throw armctl::UsageError("watch: --config: expected a configuration file");
  const armctl::ConfigResult r = armctl::load_config(*path);
  if (!r.config) {
    for (const auto& e : r.errors) std::fprintf(stderr, "%s\n", e.c_str());
    return 2;
  }
  const double seconds = args.positive("--seconds").value_or(0.0);
  const double hz = args.positive("--hz", false, "Hz").value_or(10.0);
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

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> a(argv + 1, argv + argc);
  try {
    if (a.empty() || a[0] == "--help" || a[0] == "-h") {
      usage(a.empty() ? stderr : stdout);
      return a.empty() ? 2 : 0;
    }
    if (a[0] == "info") return info(a);
    if (a[0] == "read") return read_write(a, false);
    if (a[0] == "write") return read_write(a, true);
    if (a[0] == "watch") return watch(a);
    throw armctl::UsageError("unknown command " + a[0]);
  } catch (const armctl::UsageError& e) {
    std::fprintf(stderr, "armctl-comedi: %s\n", e.what());
    usage(stderr);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "armctl-comedi: %s\n", e.what());
    return 1;
  }
}
