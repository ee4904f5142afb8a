#include "hal/comedi/plant_emulator.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "base/monotonic_clock.h"
#include "hal/comedi/comedi_codec.h"

namespace armctl::comedi {

namespace {

// The daemon's view of the device gives the codes and ranges of its D/As and encoders.
ChannelPlan emulator_plan(const ComediConfig& cc, ComediDevice& dev) {
  ComediConfig as_generic = cc;
  as_generic.board = ComediBoard::kGeneric;
  as_generic.has_enable = false;
  return plan_channels(as_generic, dev);
}

}  // namespace

PlantEmulator::PlantEmulator(const ComediConfig& comedi, const SimPlantParams& plant,
                             double period_s, std::unique_ptr<ComediDevice> device,
                             const PlantEmulatorOptions& options)
    : comedi_(comedi),
      period_s_(period_s),
      device_(std::move(device)),
      plan_(emulator_plan(comedi, *device_)),
      plant_(plant) {
  enc_subdev_ = options.encoder_subdevice.value_or(plan_.dacs[0].subdevice);
  const Sample enc_maxdata = device_->maxdata(enc_subdev_, plan_.encoders[0].channel);
  if (options.base_codes) {
    unsigned long a0 = 0, a1 = 0;
    char tail = 0;
    if (std::sscanf(options.base_codes->c_str(), "%lu,%lu%c", &a0, &a1, &tail) != 2 ||
        a0 > enc_maxdata || a1 > enc_maxdata) {
      throw std::invalid_argument("--base-codes: expected two codes A,B within 0..maxdata");
    }
    base_ = {static_cast<Sample>(a0), static_cast<Sample>(a1)};
  }
  last_raw_ = {base_[0], base_[1]};
  modulus_ = static_cast<std::uint64_t>(enc_maxdata) + 1;
  build_insns();
}

// One list to read the D/A codes back, one to write the encoder codes: as in the daemon.
void PlantEmulator::build_insns() {
  for (std::size_t i = 0; i < 2; ++i) {
    const auto& d = plan_.dacs[i];
    read_u_[i] = Insn{kInsnRead, 1, &u_codes_[i], d.subdevice, chanspec(d.channel, d.range), {}};
    write_enc_[i] =
        Insn{kInsnWrite, 1, &enc_codes_[i], enc_subdev_, chanspec(plan_.encoders[i].channel), {}};
  }
}

Eigen::Vector2d PlantEmulator::command() const {
  Eigen::Vector2d u;
  for (std::size_t i = 0; i < 2; ++i) {
    const double v = plan_.dacs[i].codec.decode(u_codes_[i]);
    u(static_cast<Eigen::Index>(i)) = comedi_.dacs[i].sign * v;
  }
  return u;
}

bool PlantEmulator::encode_counts() {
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
  return device_->do_insnlist(write_enc_.data(), 2) == 2;
}

bool PlantEmulator::catch_up_to(std::int64_t target, std::int64_t max_catch_up) {
  if (device_->do_insnlist(read_u_.data(), 2) != 2) {
    ++io_errors_;
    return false;
  }
  const Eigen::Vector2d u = command();
  max_abs_u_ = std::max(max_abs_u_, u.cwiseAbs().maxCoeff());
  if (target - plant_k_ > max_catch_up) {
    dropped_ += target - plant_k_ - max_catch_up;
    plant_k_ = target - max_catch_up;
  }
  if (target - plant_k_ > 1) late_steps_ += target - plant_k_ - 1;
  for (; plant_k_ < target; ++plant_k_, ++stepped_) plant_.step(u);
  if (!encode_counts()) ++io_errors_;
  return true;
}

void PlantEmulator::run(double duration_s, std::int64_t max_catch_up,
                        const std::function<bool()>& stop_requested) {
  const auto period_ns = static_cast<std::int64_t>(std::llround(period_s_ * 1e9));
  const std::int64_t t0 = monotonic_ns();
  std::int64_t k = 0;
  while (!stop_requested()) {
    ++k;
    sleep_until_monotonic_ns(t0 + k * period_ns);
    const std::int64_t now = monotonic_ns();
    if (duration_s > 0.0 && static_cast<double>(now - t0) * 1e-9 >= duration_s) break;
    // Catch up on the periods elapsed (wall-clock time).
    const std::int64_t target = (now - t0) / period_ns;
    if (!catch_up_to(target, max_catch_up)) continue;
    k = std::max(k, target);
  }
}

void PlantEmulator::print_start(const std::string& device) const {
  std::printf(
      "armctl-plant-emulator: %s: D/A on subdevice %u channels %u, %u; encoders on AO "
      "subdevice %u channels %u, %u (base codes %u, %u, modulo %llu); T = %g s\n",
      device.c_str(), plan_.dacs[0].subdevice, plan_.dacs[0].channel, plan_.dacs[1].channel,
      enc_subdev_, plan_.encoders[0].channel, plan_.encoders[1].channel, base_[0], base_[1],
      static_cast<unsigned long long>(modulus_), period_s_);
  std::fflush(stdout);
}

void PlantEmulator::print_end() const {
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

}  // namespace armctl::comedi
