#include "hal/comedi/comedi_hal.h"

#include <cmath>
#include <cstdio>
#include <string>

namespace armctl::comedi {

namespace {

constexpr double kDeg = M_PI / 180.0;

std::string hex(Sample v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%x", v);
  return buf;
}

std::string volts(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g V", v);
  return buf;
}

std::string where(unsigned subdev, unsigned channel) {
  return "subdevice " + std::to_string(subdev) + " channel " + std::to_string(channel);
}

[[noreturn]] void fail(const std::string& key, const std::string& what) {
  throw HalError(key + ": " + what);
}

// Subdevice exists, has one of the wanted types and the channel; returns the type.
SubdeviceType check_channel(const ComediDevice& dev, const std::string& key,
                            const ComediChannel& ch, std::initializer_list<SubdeviceType> wanted,
                            const char* wanted_text) {
  const int n_sub = dev.n_subdevices();
  const auto sub = static_cast<unsigned>(ch.subdevice);
  if (ch.subdevice < 0 || ch.subdevice >= n_sub) {
    fail(key, "subdevice " + std::to_string(ch.subdevice) + " does not exist (the device has " +
                  std::to_string(n_sub) + " subdevices, 0.." + std::to_string(n_sub - 1) + ")");
  }
  const SubdeviceType type = dev.subdevice_type(sub);
  bool ok = false;
  for (SubdeviceType t : wanted) ok = ok || t == type;
  if (!ok) {
    fail(key, "subdevice " + std::to_string(ch.subdevice) + " is " + describe(type) +
                  ", expected " + wanted_text);
  }
  const int n_chan = dev.n_channels(sub);
  if (ch.channel < 0 || ch.channel >= n_chan) {
    fail(key, "subdevice " + std::to_string(ch.subdevice) + " has " + std::to_string(n_chan) +
                  (n_chan == 1 ? " channel" : " channels") + ", channel " +
                  std::to_string(ch.channel) + " requested");
  }
  return type;
}

// The line's subdevice, channel and maxdata into plan (an EncoderPlan or a DacPlan); the s626
// has one width for each kind of line: `kind` ("a 24-bit counter") at maxdata s626_maxdata.
template <class Plan>
void read_line(const ComediDevice& dev, const std::string& key, const ComediChannel& ch, bool s626,
               const char* kind, Sample s626_maxdata, Plan& plan) {
  plan.subdevice = static_cast<unsigned>(ch.subdevice);
  plan.channel = static_cast<unsigned>(ch.channel);
  plan.maxdata = dev.maxdata(plan.subdevice, plan.channel);
  if (s626 && plan.maxdata != s626_maxdata) {
    fail(key, std::string("board s626 expects ") + kind + " (maxdata " + hex(s626_maxdata) + "), " +
                  where(plan.subdevice, plan.channel) + " has maxdata " + hex(plan.maxdata));
  }
}

// The board profile s626 only on the s626 driver.
void check_board(const ComediConfig& cfg, const ComediDevice& dev, bool s626) {
  if (s626 && dev.driver_name() != "s626") {
    fail("hal.comedi.board", "s626, but " + cfg.device + " is driven by " + dev.driver_name() +
                                 " (board " + dev.board_name() +
                                 "); use board: generic for boards other than the Sensoray 626");
  }
}

// hal.comedi.encoders[i]: a counter (or, generic, an analog input) with enough codes, distinct
// from encoders[0], and its scale to radians.
EncoderPlan plan_encoder(const ComediConfig& cfg, const ComediDevice& dev, bool s626,
                         std::size_t i) {
  const std::string key = "hal.comedi.encoders[" + std::to_string(i) + "]";
  const ComediChannel& ch = cfg.encoders[i];
  EncoderPlan e;
  e.type = s626 ? check_channel(dev, key, ch, {SubdeviceType::kCounter}, "a counter")
                : check_channel(dev, key, ch, {SubdeviceType::kCounter, SubdeviceType::kAi},
                                "a counter or an analog input");
  read_line(dev, key, ch, s626, "a 24-bit counter", kS626CounterMaxdata, e);
  if (e.maxdata < 3) {
    fail(key, where(e.subdevice, e.channel) + " has maxdata " + hex(e.maxdata) +
                  ": too few codes to count an encoder");
  }
  if (s626 && e.channel >= 4) {
    fail(key,
         "counter channels 4 and 5 (1B, 2B) serve the s626 driver's analog-input timing; "
         "wire the encoders to counter channels 0..3 (normally 0 and 1)");
  }
  if (i == 1 && cfg.encoders[0].subdevice == ch.subdevice &&
      cfg.encoders[0].channel == ch.channel) {
    fail(key, where(e.subdevice, e.channel) + " is also hal.comedi.encoders[0]");
  }
  e.scale.q0_rad = cfg.encoder_q0_deg[i] * kDeg;
  e.scale.sign = ch.sign;
  e.scale.counts_per_rev = cfg.encoder_counts_per_rev[i];
  if (e.scale.counts_per_rev <= 0) fail(key + ".counts_per_rev", "expected a positive count");
  return e;
}

// The D/A's range ch.range: one the device has, readable; sets d.range_info.
void read_dac_range(const ComediDevice& dev, const std::string& key, const ComediChannel& ch,
                    DacPlan& d) {
  const int n_ranges = dev.n_ranges(d.subdevice, d.channel);
  if (ch.range < 0 || ch.range >= n_ranges) {
    fail(key,
         where(d.subdevice, d.channel) + " has " + std::to_string(n_ranges) +
             (n_ranges == 1 ? " range (0)" : " ranges (0.." + std::to_string(n_ranges - 1) + ")") +
             ", range " + std::to_string(ch.range) + " requested");
  }
  const std::optional<RangeInfo> r = dev.range(d.subdevice, d.channel, d.range);
  if (!r)
    fail(key,
         where(d.subdevice, d.channel) + " range " + std::to_string(ch.range) + " cannot be read");
  d.range_info = *r;
}

// The D/A's voltage limit [V]: limit_V, or the range's full scale; the range must be in volts
// and bipolar (symmetric on the s626), and the limit within it.
double dac_limit(const ComediConfig& cfg, const std::string& key, const ComediChannel& ch,
                 const DacPlan& d, bool s626, std::size_t i) {
  const RangeInfo& r = d.range_info;
  const std::string range_text = "range " + std::to_string(ch.range) + " of " +
                                 where(d.subdevice, d.channel) + " (" + volts(r.min) + " .. " +
                                 volts(r.max) + ")";
  if (r.unit != RangeUnit::kVolt) fail(key, range_text + " is not in volts");
  if (!(r.min < 0.0 && r.max > 0.0)) {
    fail(key, range_text + " is not bipolar; the amplifiers need both signs");
  }
  if (s626 && std::abs(r.min + r.max) > 1e-9) {
    fail(key, range_text + " is not symmetric, which board s626 expects");
  }
  const double full = std::min(-r.min, r.max);
  const double limit = cfg.dac_limit_V[i] > 0.0 ? cfg.dac_limit_V[i] : full;
  if (limit > full + 1e-9) {
    fail(key + ".limit_V", volts(limit) + " exceeds " + range_text);
  }
  return limit;
}

// hal.comedi.dacs[i]: an analog output with a usable range, distinct from dacs[0], and its codec.
DacPlan plan_dac(const ComediConfig& cfg, const ComediDevice& dev, Board board, std::size_t i) {
  const bool s626 = board == Board::kS626;
  const std::string key = "hal.comedi.dacs[" + std::to_string(i) + "]";
  const ComediChannel& ch = cfg.dacs[i];
  DacPlan d;
  check_channel(dev, key, ch, {SubdeviceType::kAo}, "an analog output");
  read_line(dev, key, ch, s626, "a 14-bit D/A", kS626AoMaxdata, d);
  d.range = static_cast<unsigned>(ch.range);
  read_dac_range(dev, key, ch, d);
  const double limit = dac_limit(cfg, key, ch, d, s626, i);
  if (i == 1 && cfg.dacs[0].subdevice == ch.subdevice && cfg.dacs[0].channel == ch.channel) {
    fail(key, where(d.subdevice, d.channel) + " is also hal.comedi.dacs[0]");
  }
  d.codec = DacCodec(board, d.range_info, d.maxdata, ch.sign, limit);
  return d;
}

// The enable and heartbeat lines, where configured: digital outputs, not the same line.
void plan_digital_lines(const ComediConfig& cfg, const ComediDevice& dev, ChannelPlan& plan) {
  if (cfg.has_enable) {
    const std::string key = "hal.comedi.enable";
    check_channel(dev, key, cfg.enable, {SubdeviceType::kDio, SubdeviceType::kDo},
                  "a digital output or digital I/O");
    plan.enable.present = true;
    plan.enable.subdevice = static_cast<unsigned>(cfg.enable.subdevice);
    plan.enable.channel = static_cast<unsigned>(cfg.enable.channel);
  }
  if (cfg.has_heartbeat) {
    const std::string key = "hal.comedi.heartbeat";
    check_channel(dev, key, cfg.heartbeat, {SubdeviceType::kDio, SubdeviceType::kDo},
                  "a digital output or digital I/O");
    if (cfg.has_enable && cfg.enable.subdevice == cfg.heartbeat.subdevice &&
        cfg.enable.channel == cfg.heartbeat.channel) {
      fail(key, where(static_cast<unsigned>(cfg.heartbeat.subdevice),
                      static_cast<unsigned>(cfg.heartbeat.channel)) +
                    " is also hal.comedi.enable");
    }
    plan.heartbeat.present = true;
    plan.heartbeat.subdevice = static_cast<unsigned>(cfg.heartbeat.subdevice);
    plan.heartbeat.channel = static_cast<unsigned>(cfg.heartbeat.channel);
  }
}

}  // namespace

ChannelPlan plan_channels(const ComediConfig& cfg, const ComediDevice& dev) {
  ChannelPlan plan;
  plan.board = cfg.board;
  const bool s626 = plan.board == Board::kS626;
  check_board(cfg, dev, s626);
  for (std::size_t i = 0; i < 2; ++i) plan.encoders[i] = plan_encoder(cfg, dev, s626, i);
  for (std::size_t i = 0; i < 2; ++i) plan.dacs[i] = plan_dac(cfg, dev, plan.board, i);
  plan_digital_lines(cfg, dev, plan);
  return plan;
}

ComediHal::ComediHal(const ComediConfig& cfg, std::unique_ptr<ComediDevice> device, SetupMode mode)
    : device_(std::move(device)), outputs_only_(mode == SetupMode::kOutputsOnly) {
  if (!device_) throw HalError("hal.comedi: no device");
  plan_ = plan_channels(cfg, *device_);
  for (std::size_t i = 0; i < 2; ++i) {
    const EncoderPlan& e = plan_.encoders[i];
    read_list_[i] = Insn{kInsnRead, 1, &read_data_[i], e.subdevice, chanspec(e.channel), {}};
    unwrap_[i] = CountUnwrapper(e.maxdata);
    const DacPlan& d = plan_.dacs[i];
    write_list_[i] =
        Insn{kInsnWrite, 1, &write_data_[i], d.subdevice, chanspec(d.channel, d.range), {}};
    write_data_[i] = d.codec.zero_code();
  }
  if (plan_.enable.present) {
    enable_insn_ = Insn{
        kInsnWrite, 1, &enable_data_, plan_.enable.subdevice, chanspec(plan_.enable.channel), {}};
  }
  if (plan_.heartbeat.present) {
    write_list_[2] = Insn{kInsnWrite,
                          1,
                          &heartbeat_data_,
                          plan_.heartbeat.subdevice,
                          chanspec(plan_.heartbeat.channel),
                          {}};
  }
  setup(mode);
}

void ComediHal::setup(SetupMode mode) {
  const auto device_error = [this](const std::string& key, const std::string& what) {
    throw HalError(key + ": " + what + " failed: " + device_->error_text());
  };
  // Outputs first: whatever the card held before, the amplifiers see 0 V from here on.
  if (write_zero() != HalStatus::kOk) device_error("hal.comedi.dacs", "writing 0 V");
  if (plan_.enable.present) {
    configure_output_line(plan_.enable, "hal.comedi.enable");
    if (set_enable(false) != HalStatus::kOk) device_error("hal.comedi.enable", "driving it low");
  }
  if (plan_.heartbeat.present) {
    configure_output_line(plan_.heartbeat, "hal.comedi.heartbeat");
    heartbeat_data_ = 0;
    if (device_->do_insnlist(&write_list_[2], 1) != 1) {
      device_error("hal.comedi.heartbeat", "driving it low");
    }
  }
  if (mode == SetupMode::kOutputsOnly) return;
  if (plan_.board == Board::kS626) {
    for (std::size_t i = 0; i < 2; ++i) {
      const EncoderPlan& e = plan_.encoders[i];
      // INSN_CONFIG n = 1, data[0] = 0 (counter mode, preload 0), then INSN_WRITE: the
      // software index pulse loads the preload into the counter.
      std::array<Sample, 2> data{0, kS626Preload};
      std::array<Insn, 2> list{Insn{kInsnConfig, 1, &data[0], e.subdevice, chanspec(e.channel), {}},
                               Insn{kInsnWrite, 1, &data[1], e.subdevice, chanspec(e.channel), {}}};
      if (device_->do_insnlist(list.data(), 2) != 2) {
        device_error("hal.comedi.encoders[" + std::to_string(i) + "]",
                     "counter set-up (INSN_CONFIG, INSN_WRITE preload " +
                         std::to_string(kS626Preload) + ") on " + where(e.subdevice, e.channel));
      }
      unwrap_[i].reset(kS626Preload, 0);
    }
  }
  if (device_->do_insnlist(read_list_.data(), 2) != 2) {
    device_error("hal.comedi.encoders", "the first read");
  }
  for (std::size_t i = 0; i < 2; ++i) {
    // s626: counts since the preload; generic: the code read now is the preload count.
    if (plan_.board == Board::kS626) {
      (void)unwrap_[i].update(read_data_[i]);
    } else {
      unwrap_[i].reset(read_data_[i], 0);
    }
  }
}

void ComediHal::configure_output_line(const EnablePlan& line, const std::string& key) {
  Sample direction = kConfigDioOutput;
  Insn config{kInsnConfig, 1, &direction, line.subdevice, chanspec(line.channel), {}};
  if (device_->do_insnlist(&config, 1) != 1) {
    throw HalError(key + ": configuring " + where(line.subdevice, line.channel) +
                   " as an output failed: " + device_->error_text());
  }
}

ComediHal::~ComediHal() { close(); }

void ComediHal::close() noexcept {
  if (!device_) return;
  (void)write_zero();
  (void)set_enable(false);
}

void ComediHal::set_error(const char* what, const char* detail) noexcept {
  // By hand rather than snprintf: nothing here may allocate or lock.
  std::size_t n = 0;
  const auto put = [&](const char* s) {
    for (; s && *s && n + 1 < error_.size(); ++s) error_[n++] = *s;
  };
  put(what);
  put(": ");
  put(detail);
  error_[n] = '\0';
}

HalStatus ComediHal::read(HalReading& out) noexcept {
  if (outputs_only_) {
    set_error("encoder read", "the backend was opened for the outputs only");
    return HalStatus::kReadFailed;
  }
  if (device_->do_insnlist(read_list_.data(), 2) != 2) {
    set_error("encoder read", device_->error_text());
    return HalStatus::kReadFailed;
  }
  for (std::size_t i = 0; i < 2; ++i) {
    const std::int64_t counts = unwrap_[i].update(read_data_[i]);
    out.counts[i] = counts;
    out.q(static_cast<Eigen::Index>(i)) = plan_.encoders[i].scale.angle(counts);
  }
  out.has_exact_qdot = false;
  out.exact_qdot.setZero();
  return HalStatus::kOk;
}

HalStatus ComediHal::write_codes(const char* what, bool with_heartbeat) noexcept {
  const unsigned n = with_heartbeat && plan_.heartbeat.present ? 3u : 2u;
  if (with_heartbeat && plan_.heartbeat.present) heartbeat_data_ ^= 1u;  // one edge per tick
  if (device_->do_insnlist(write_list_.data(), n) != static_cast<int>(n)) {
    set_error(what, device_->error_text());
    return HalStatus::kWriteFailed;
  }
  return HalStatus::kOk;
}

HalStatus ComediHal::write(const Eigen::Vector2d& u_V) noexcept {
  for (std::size_t i = 0; i < 2; ++i) {
    write_data_[i] = plan_.dacs[i].codec.encode(u_V(static_cast<Eigen::Index>(i)));
  }
  const HalStatus s = write_codes("D/A write", true);
  if (s == HalStatus::kOk && !u_V.allFinite()) {
    // encode() gave the 0 V code for the non-finite component; the loop must still hear of it.
    set_error("D/A write", "non-finite command (0 V written)");
    return HalStatus::kWriteFailed;
  }
  return s;
}

HalStatus ComediHal::write_zero() noexcept {
  for (std::size_t i = 0; i < 2; ++i) write_data_[i] = plan_.dacs[i].codec.zero_code();
  return write_codes("D/A write of 0 V", false);
}

HalStatus ComediHal::set_enable(bool on) noexcept {
  if (!plan_.enable.present) return HalStatus::kOk;
  enable_data_ = on ? 1u : 0u;
  if (device_->do_insnlist(&enable_insn_, 1) != 1) {
    set_error(on ? "amplifier enable (high)" : "amplifier enable (low)", device_->error_text());
    return HalStatus::kWriteFailed;
  }
  return HalStatus::kOk;
}

Eigen::Vector2d ComediHal::reference_posture() const noexcept {
  return {plan_.encoders[0].scale.q0_rad, plan_.encoders[1].scale.q0_rad};
}

std::unique_ptr<ComediHal> make_comedi_hal(const ComediConfig& cfg, SetupMode mode) {
  const Board board = cfg.board;
  std::string reason;
  std::unique_ptr<ComediDevice> dev = open_libcomedi(cfg.device, reason);
  if (!dev) throw HalError(open_error_message(cfg.device, reason, board));
  return std::make_unique<ComediHal>(cfg, std::move(dev), mode);
}

}  // namespace armctl::comedi
