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
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli/cli.h"
#include "config/config.h"
#include "config/output_file.h"
#include "hal/comedi/comedi_codec.h"
#include "hal/comedi/comedi_device.h"
#include "hal/comedi/comedi_hal.h"
#include "hal/sim/sim_config.h"
#include "hal/sim/sim_plant.h"

namespace {

using armctl::comedi::Insn;
using armctl::comedi::Sample;

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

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

struct EmulatorFlags {
  std::optional<std::string> config, device, base_codes, ready_file;
  std::optional<double> duration_s;
  std::optional<long long> encoder_subdevice, priority, max_catch_up;
};

// The plant behind the device: the D/A codes read back in, the encoder codes written out.
class Emulator {
 public:
  Emulator(const armctl::Config& cfg, std::unique_ptr<armctl::comedi::ComediDevice> dev,
           const EmulatorFlags& f)
      : cfg_(cfg),
        dev_(std::move(dev)),
        plan_(plan_of(cfg.hal.comedi, *dev_)),
        plant_(armctl::sim_plant_params(cfg.plant, cfg.loop.period_s)) {
    enc_subdev_ = static_cast<unsigned>(f.encoder_subdevice.value_or(plan_.dacs[0].subdevice));
    const Sample enc_maxdata = dev_->maxdata(enc_subdev_, plan_.encoders[0].channel);
    if (f.base_codes) {
      unsigned long a0 = 0, a1 = 0;
      char tail = 0;
      if (std::sscanf(f.base_codes->c_str(), "%lu,%lu%c", &a0, &a1, &tail) != 2 ||
          a0 > enc_maxdata || a1 > enc_maxdata) {
        throw armctl::UsageError("--base-codes: expected two codes A,B within 0..maxdata");
      }
      base_ = {static_cast<Sample>(a0), static_cast<Sample>(a1)};
    }
    last_raw_ = {base_[0], base_[1]};
    modulus_ = static_cast<std::uint64_t>(enc_maxdata) + 1;
    build_insns();
  }

  // Writes the plant's encoder codes; false on an I/O error.
  bool encode_counts();
  // Steps the plant in wall-clock time until a signal or duration_s (0: no end).
  void run(double duration_s, std::int64_t max_catch_up);
  void print_start(const std::string& device) const;
  void print_end() const;
  [[nodiscard]] const char* error_text() const { return dev_->error_text(); }
  [[nodiscard]] std::int64_t io_errors() const { return io_errors_; }

 private:
  // The daemon's view of the device gives the codes and ranges of its D/As and encoders.
  static armctl::comedi::ChannelPlan plan_of(const armctl::ComediConfig& cc,
                                             armctl::comedi::ComediDevice& dev) {
    armctl::ComediConfig as_generic = cc;
    as_generic.board = armctl::ComediBoard::kGeneric;
    as_generic.has_enable = false;
    return armctl::comedi::plan_channels(as_generic, dev);
  }
  // One list to read the D/A codes back, one to write the encoder codes: as in the daemon.
  void build_insns() {
    for (std::size_t i = 0; i < 2; ++i) {
      const auto& d = plan_.dacs[i];
      read_u_[i] = Insn{armctl::comedi::kInsnRead,
                        1,
                        &u_codes_[i],
                        d.subdevice,
                        armctl::comedi::chanspec(d.channel, d.range),
                        {}};
      write_enc_[i] = Insn{armctl::comedi::kInsnWrite,
                           1,
                           &enc_codes_[i],
                           enc_subdev_,
                           armctl::comedi::chanspec(plan_.encoders[i].channel),
                           {}};
    }
  }
  // The command the amplifier sees: the board's output voltage through the wiring's sign [V].
  Eigen::Vector2d command() const {
    Eigen::Vector2d u;
    for (std::size_t i = 0; i < 2; ++i) {
      const double v = plan_.dacs[i].codec.decode(u_codes_[i]);
      u(static_cast<Eigen::Index>(i)) = cfg_.hal.comedi.dacs[i].sign * v;
    }
    return u;
  }

  const armctl::Config& cfg_;
  std::unique_ptr<armctl::comedi::ComediDevice> dev_;
  armctl::comedi::ChannelPlan plan_;
  armctl::SimPlant plant_;
  unsigned enc_subdev_ = 0;
  std::array<Sample, 2> base_{65530, 3};  // near the wrap: both directions get crossed
  std::uint64_t modulus_ = 0;
  std::array<Sample, 2> u_codes_{}, enc_codes_{};
  std::array<Insn, 2> read_u_{}, write_enc_{};
  std::array<std::int64_t, 2> counts_{0, 0};
  std::array<long, 2> wraps_up_{0, 0}, wraps_down_{0, 0};
  std::array<std::int64_t, 2> last_raw_{0, 0};
  std::int64_t late_steps_ = 0, dropped_ = 0, stepped_ = 0, io_errors_ = 0;
  double max_abs_u_ = 0.0;
};

bool Emulator::encode_counts() {
  for (std::size_t i = 0; i < 2; ++i) {
    const auto& e = plan_.encoders[i].scale;
    // The counter's own count: the joint's counts through the wiring's sign.
    const double delta = 2.0 * M_PI / e.counts_per_rev;
    const double c =
        std::floor((plant_.q()(static_cast<Eigen::Index>(i)) - e.q0_rad) / delta * e.sign + 0.5);
    counts_[i] = static_cast<std::int64_t>(c);
    const auto m_i = static_cast<std::int64_t>(modulus_);
    const std::int64_t raw = ((static_cast<std::int64_t>(base_[i]) + counts_[i]) % m_i + m_i) % m_i;
    if (raw - last_raw_[i] < -m_i / 2) ++wraps_up_[i];
    if (raw - last_raw_[i] > m_i / 2) ++wraps_down_[i];
    last_raw_[i] = raw;
    enc_codes_[i] = static_cast<Sample>(raw);
  }
  return dev_->do_insnlist(write_enc_.data(), 2) == 2;
}

void Emulator::run(double duration_s, std::int64_t max_catch_up) {
  const auto period_ns = static_cast<std::int64_t>(std::llround(cfg_.loop.period_s * 1e9));
  const std::int64_t t0 = now_ns();
  std::int64_t plant_k = 0;
  std::int64_t k = 0;
  while (!g_stop) {
    ++k;
    sleep_until(t0 + k * period_ns);
    const std::int64_t now = now_ns();
    if (duration_s > 0.0 && static_cast<double>(now - t0) * 1e-9 >= duration_s) break;
    if (dev_->do_insnlist(read_u_.data(), 2) != 2) {
      ++io_errors_;
      continue;
    }
    const Eigen::Vector2d u = command();
    max_abs_u_ = std::max(max_abs_u_, u.cwiseAbs().maxCoeff());
    // Catch up on the periods elapsed (wall-clock time), at most max_catch_up at once.
    const std::int64_t target = (now - t0) / period_ns;
    if (target - plant_k > max_catch_up) {
      dropped_ += target - plant_k - max_catch_up;
      plant_k = target - max_catch_up;
    }
    if (target - plant_k > 1) late_steps_ += target - plant_k - 1;
    for (; plant_k < target; ++plant_k, ++stepped_) plant_.step(u);
    k = std::max(k, target);
    if (!encode_counts()) ++io_errors_;
  }
}

void Emulator::print_start(const std::string& device) const {
  std::printf(
      "armctl-plant-emulator: %s: D/A on subdevice %u channels %u, %u; encoders on AO "
      "subdevice %u channels %u, %u (base codes %u, %u, modulo %llu); T = %g s\n",
      device.c_str(), plan_.dacs[0].subdevice, plan_.dacs[0].channel, plan_.dacs[1].channel,
      enc_subdev_, plan_.encoders[0].channel, plan_.encoders[1].channel, base_[0], base_[1],
      static_cast<unsigned long long>(modulus_), cfg_.loop.period_s);
  std::fflush(stdout);
}

void Emulator::print_end() const {
  const Eigen::Vector2d q_deg = plant_.q() * (180.0 / M_PI);
  std::printf(
      "armctl-plant-emulator: %lld periods stepped, %lld of them caught up late, "
      "%lld dropped, %lld I/O errors; "
      "max |u| %.3f V; q = [%.3f, %.3f] deg; counts [%lld, %lld]; wraps up [%ld, %ld] "
      "down [%ld, %ld]\n",
      static_cast<long long>(stepped_), static_cast<long long>(late_steps_),
      static_cast<long long>(dropped_), static_cast<long long>(io_errors_), max_abs_u_, q_deg(0),
      q_deg(1), static_cast<long long>(counts_[0]), static_cast<long long>(counts_[1]),
      wraps_up_[0], wraps_up_[1], wraps_down_[0], wraps_down_[1]);
}

int run(const EmulatorFlags& f) {
  const armctl::ConfigResult r = armctl::load_config(*f.config);
  if (!r.config) {
    for (const auto& e : r.errors) std::fprintf(stderr, "%s\n", e.c_str());
    return 2;
  }
  const armctl::Config& cfg = *r.config;
  const std::string device = f.device.value_or(cfg.hal.comedi.device);
  std::string reason;
  auto dev = armctl::comedi::open_libcomedi(device, reason);
  if (!dev) {
    std::fprintf(stderr, "armctl-plant-emulator: %s\n",
                 armctl::comedi::open_error_message(device, reason, armctl::comedi::Board::kGeneric)
                     .c_str());
    return 1;
  }
  Emulator emulator(cfg, std::move(dev), f);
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
    if (const std::string e = armctl::write_file(*f.ready_file, ""); !e.empty()) {
      std::fprintf(stderr, "armctl-plant-emulator: --ready-file %s\n", e.c_str());
    }
  }
  emulator.print_start(device);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  emulator.run(f.duration_s.value_or(0.0), f.max_catch_up.value_or(20));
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

// CLI11 reports bad usage through cli::run; what is left (a failed allocation while the flags
// are defined) ends here instead of in std::terminate.
int main(int argc, char** argv) {
  try {
    return program(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", "armctl-plant-emulator", e.what());
  } catch (...) {
    std::fprintf(stderr, "%s: unknown error\n", "armctl-plant-emulator");
  }
  return 2;
}
