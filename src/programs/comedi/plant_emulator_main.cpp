// armctl-plant-emulator: the simulated arm (SimPlant, (43)-(48)) on the far side of a Comedi
// device, for closing the loop through a real kernel driver without hardware. Made for the
// comedi_test driver, whose AI channel k reads back the code last written to AO channel k:
//   - the daemon writes its commands to the D/As of hal.comedi.dacs (AO 0/1);
//   - this program reads those codes back (AO readback), turns them into volts as the board
//     would, applies them to the plant for each elapsed period, and writes the plant's encoder
//     counts, offset and wrapped modulo maxdata + 1, to AO channel k of each encoder's AI
//     channel k (AO 2/3), where the daemon reads them as its "encoders".
// It paces itself on CLOCK_MONOTONIC at loop.period_s and steps the plant once per elapsed
// period (several after a late wake-up), so the plant keeps wall-clock time like the real arm.
#include <sched.h>
#include <signal.h>
#include <time.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "config/config.h"
#include "hal/comedi/comedi_codec.h"
#include "hal/comedi/comedi_device.h"
#include "hal/comedi/comedi_hal.h"
#include "hal/sim/sim_config.h"
#include "hal/sim/sim_plant.h"
#include "programs/cli.h"

namespace {

using armctl::comedi::Insn;
using armctl::comedi::Sample;

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

void usage(std::FILE* f) {
  std::fputs(
      "usage: armctl-plant-emulator --config FILE [--device DEV] [--duration S]\n"
      "                             [--base-codes A,B] [--encoder-subdevice N] [--priority P]\n"
      "                             [--ready-file PATH] [--max-catch-up N]\n"
      "  Emulates the arm behind a comedi_test device: reads the daemon's D/A codes back from\n"
      "  hal.comedi.dacs, integrates the plant, writes encoder codes (base + counts, wrapped)\n"
      "  to AO channel k of the --encoder-subdevice (default: the D/As' subdevice) for each\n"
      "  encoder on AI channel k. --ready-file is created once the first codes are written.\n"
      "  After a late wake-up the plant is stepped through the elapsed periods, at most N\n"
      "  (default 20) at once: beyond that its time lags, so that a stalled VM shows the\n"
      "  daemon a slower arm rather than a jump.\n",
      f);
}

std::int64_t now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

void sleep_until(std::int64_t t_ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t_ns / 1000000000);
  ts.tv_nsec = static_cast<long>(t_ns % 1000000000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR && !g_stop) {
  }
}

int run(const std::vector<std::string>& argv) {
  const armctl::Args args(argv,
                          {"--config", "--device", "--duration", "--base-codes",
                           "--encoder-subdevice", "--priority", "--ready-file", "--max-catch-up"},
                          {"--help"});
  if (args.has("--help")) {
    usage(stdout);
    return 0;
  }
  const auto path = args.get("--config");
  if (!path) throw armctl::UsageError("--config: expected a configuration file");
  const armctl::ConfigResult r = armctl::load_config(*path);
  if (!r.config) {
    for (const auto& e : r.errors) std::fprintf(stderr, "%s\n", e.c_str());
    return 2;
  }
  const armctl::Config& cfg = *r.config;
  const armctl::ComediConfig& cc = cfg.hal.comedi;
  const std::string device = args.get("--device").value_or(cc.device);
  const double duration_s = args.positive("--duration").value_or(0.0);
  const std::int64_t max_catch_up = args.integer("--max-catch-up", 1, 100000).value_or(20);

  std::string reason;
  auto dev = armctl::comedi::open_libcomedi(device, reason);
  if (!dev) {
    std::fprintf(stderr, "armctl-plant-emulator: %s\n",
                 armctl::comedi::open_error_message(device, reason, armctl::comedi::Board::kGeneric)
                     .c_str());
    return 1;
  }
  // The daemon's view of the device tells us the codes and ranges of its D/As and encoders.
  armctl::ComediConfig as_generic = cc;
  as_generic.board = armctl::ComediBoard::kGeneric;
  as_generic.has_enable = false;
  const armctl::comedi::ChannelPlan plan = armctl::comedi::plan_channels(as_generic, *dev);
  const auto enc_subdev = static_cast<unsigned>(
      args.integer("--encoder-subdevice", 0, 255).value_or(plan.dacs[0].subdevice));
  const Sample enc_maxdata = dev->maxdata(enc_subdev, plan.encoders[0].channel);

  std::array<Sample, 2> base{65530, 3};  // near the wrap: both directions get crossed
  if (const auto b = args.get("--base-codes")) {
    unsigned long a0 = 0, a1 = 0;
    char tail = 0;
    if (std::sscanf(b->c_str(), "%lu,%lu%c", &a0, &a1, &tail) != 2 || a0 > enc_maxdata ||
        a1 > enc_maxdata) {
      throw armctl::UsageError("--base-codes: expected two codes A,B within 0..maxdata");
    }
    base = {static_cast<Sample>(a0), static_cast<Sample>(a1)};
  }
  if (const auto p = args.integer("--priority", 1, 99)) {
    sched_param sp{};
    sp.sched_priority = static_cast<int>(*p);
    if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
      std::perror("armctl-plant-emulator: SCHED_FIFO (going on without)");
    }
  }

  armctl::SimPlant plant(armctl::sim_plant_params(cfg.plant, cfg.loop.period_s));
  const double period_s = cfg.loop.period_s;
  const auto period_ns = static_cast<std::int64_t>(std::llround(period_s * 1e9));

  // One list to read the D/A codes back, one to write the encoder codes: as in the daemon.
  std::array<Sample, 2> u_codes{}, enc_codes{};
  std::array<Insn, 2> read_u{}, write_enc{};
  for (std::size_t i = 0; i < 2; ++i) {
    const auto& d = plan.dacs[i];
    read_u[i] = Insn{armctl::comedi::kInsnRead,
                     1,
                     &u_codes[i],
                     d.subdevice,
                     armctl::comedi::chanspec(d.channel, d.range),
                     {}};
    write_enc[i] = Insn{armctl::comedi::kInsnWrite,
                        1,
                        &enc_codes[i],
                        enc_subdev,
                        armctl::comedi::chanspec(plan.encoders[i].channel),
                        {}};
  }
  const std::uint64_t modulus = static_cast<std::uint64_t>(enc_maxdata) + 1;
  std::array<std::int64_t, 2> counts{0, 0};
  std::array<long, 2> wraps_up{0, 0}, wraps_down{0, 0};
  std::array<std::int64_t, 2> last_raw{base[0], base[1]};
  const auto encode_counts = [&]() {
    for (std::size_t i = 0; i < 2; ++i) {
      const auto& e = plan.encoders[i].scale;
      // The counter's own count: the joint's counts through the wiring's sign.
      const double delta = 2.0 * M_PI / e.counts_per_rev;
      const double c =
          std::floor((plant.q()(static_cast<Eigen::Index>(i)) - e.q0_rad) / delta * e.sign + 0.5);
      counts[i] = static_cast<std::int64_t>(c);
      const auto m_i = static_cast<std::int64_t>(modulus);
      const std::int64_t raw = ((static_cast<std::int64_t>(base[i]) + counts[i]) % m_i + m_i) % m_i;
      if (raw - last_raw[i] < -m_i / 2) ++wraps_up[i];
      if (raw - last_raw[i] > m_i / 2) ++wraps_down[i];
      last_raw[i] = raw;
      enc_codes[i] = static_cast<Sample>(raw);
    }
    return dev->do_insnlist(write_enc.data(), 2) == 2;
  };
  if (!encode_counts()) {
    std::fprintf(stderr, "armctl-plant-emulator: writing encoder codes failed: %s\n",
                 dev->error_text());
    return 1;
  }
  if (const auto f = args.get("--ready-file")) {
    if (std::FILE* fp = std::fopen(f->c_str(), "w")) std::fclose(fp);
  }
  std::printf(
      "armctl-plant-emulator: %s: D/A on subdevice %u channels %u, %u; encoders on AO "
      "subdevice %u channels %u, %u (base codes %u, %u, modulo %llu); T = %g s\n",
      device.c_str(), plan.dacs[0].subdevice, plan.dacs[0].channel, plan.dacs[1].channel,
      enc_subdev, plan.encoders[0].channel, plan.encoders[1].channel, base[0], base[1],
      static_cast<unsigned long long>(modulus), period_s);
  std::fflush(stdout);

  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  const std::int64_t t0 = now_ns();
  std::int64_t plant_k = 0;
  std::int64_t k = 0;
  std::int64_t late_steps = 0, dropped = 0, stepped = 0, io_errors = 0;
  double max_abs_u = 0.0;
  while (!g_stop) {
    ++k;
    sleep_until(t0 + k * period_ns);
    const std::int64_t now = now_ns();
    if (duration_s > 0.0 && static_cast<double>(now - t0) * 1e-9 >= duration_s) break;
    if (dev->do_insnlist(read_u.data(), 2) != 2) {
      ++io_errors;
      continue;
    }
    Eigen::Vector2d u;
    for (std::size_t i = 0; i < 2; ++i) {
      // The board's output voltage, seen by the amplifier as the joint's command via the sign.
      const double v = plan.dacs[i].codec.decode(u_codes[i]);
      u(static_cast<Eigen::Index>(i)) = cc.dacs[i].sign * v;
    }
    max_abs_u = std::max(max_abs_u, u.cwiseAbs().maxCoeff());
    // Catch up on the periods elapsed (wall-clock time), at most max_catch_up at once.
    const std::int64_t target = (now - t0) / period_ns;
    if (target - plant_k > max_catch_up) {
      dropped += target - plant_k - max_catch_up;
      plant_k = target - max_catch_up;
    }
    if (target - plant_k > 1) late_steps += target - plant_k - 1;
    for (; plant_k < target; ++plant_k, ++stepped) plant.step(u);
    k = std::max(k, target);
    if (!encode_counts()) ++io_errors;
  }
  const Eigen::Vector2d q_deg = plant.q() * (180.0 / M_PI);
  std::printf(
      "armctl-plant-emulator: %lld periods stepped, %lld of them caught up late, "
      "%lld dropped, %lld I/O errors; "
      "max |u| %.3f V; q = [%.3f, %.3f] deg; counts [%lld, %lld]; wraps up [%ld, %ld] "
      "down [%ld, %ld]\n",
      static_cast<long long>(stepped), static_cast<long long>(late_steps),
      static_cast<long long>(dropped), static_cast<long long>(io_errors), max_abs_u, q_deg(0),
      q_deg(1), static_cast<long long>(counts[0]), static_cast<long long>(counts[1]), wraps_up[0],
      wraps_up[1], wraps_down[0], wraps_down[1]);
  return io_errors == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(std::vector<std::string>(argv + 1, argv + argc));
  } catch (const armctl::UsageError& e) {
    std::fprintf(stderr, "armctl-plant-emulator: %s\n", e.what());
    usage(stderr);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "armctl-plant-emulator: %s\n", e.what());
    return 1;
  }
}
