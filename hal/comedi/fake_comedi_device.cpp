#include "hal/comedi/fake_comedi_device.h"

#include <stdexcept>

namespace armctl::comedi {

namespace {
constexpr std::size_t kLogCapacity = 1 << 16;
constexpr const char* kInvalid = "Invalid argument";

unsigned chan_of(std::uint32_t cs) { return cs & 0xffffu; }
unsigned range_of(std::uint32_t cs) { return (cs >> 16) & 0xffu; }
}  // namespace

DeviceInfo s626_device_info() {
  DeviceInfo d;
  d.driver = "s626";
  d.board = "s626";
  const RangeInfo dig{0.0, 1.0, RangeUnit::kVolt};
  d.subdevices = {
      {SubdeviceType::kAi,
       16,
       0x3fff,
       {{-5.0, 5.0, RangeUnit::kVolt}, {-10.0, 10.0, RangeUnit::kVolt}}},
      {SubdeviceType::kAo, 4, 0x3fff, {{-10.0, 10.0, RangeUnit::kVolt}}},
      {SubdeviceType::kDio, 16, 1, {dig}},
      {SubdeviceType::kDio, 16, 1, {dig}},
      {SubdeviceType::kDio, 16, 1, {dig}},
      {SubdeviceType::kCounter, 6, 0xffffff, {{0.0, 1.0, RangeUnit::kNone}}},
  };
  return d;
}

DeviceInfo comedi_test_device_info() {
  DeviceInfo d;
  d.driver = "comedi_test";
  d.board = "comedi_test";
  const std::vector<RangeInfo> ranges{{-10.0, 10.0, RangeUnit::kVolt},
                                      {-5.0, 5.0, RangeUnit::kVolt}};
  d.subdevices = {{SubdeviceType::kAi, 8, 0xffff, ranges}, {SubdeviceType::kAo, 8, 0xffff, ranges}};
  return d;
}

FakeComediDevice::FakeComediDevice(DeviceInfo info) : info_(std::move(info)) {
  for (const FakeSubdevice& s : info_.subdevices) {
    values_.emplace_back(static_cast<std::size_t>(s.n_channels), Sample{0});
  }
  log_.reserve(kLogCapacity);
}

SubdeviceType FakeComediDevice::subdevice_type(unsigned subdev) const {
  return subdev < info_.subdevices.size() ? info_.subdevices[subdev].type : SubdeviceType::kUnused;
}
int FakeComediDevice::n_channels(unsigned subdev) const {
  return subdev < info_.subdevices.size() ? info_.subdevices[subdev].n_channels : -1;
}
Sample FakeComediDevice::maxdata(unsigned subdev, unsigned) const {
  return subdev < info_.subdevices.size() ? info_.subdevices[subdev].maxdata : 0;
}
int FakeComediDevice::n_ranges(unsigned subdev, unsigned) const {
  return subdev < info_.subdevices.size() ? static_cast<int>(info_.subdevices[subdev].ranges.size())
                                          : -1;
}
std::optional<RangeInfo> FakeComediDevice::range(unsigned subdev, unsigned, unsigned range) const {
  if (subdev >= info_.subdevices.size()) return std::nullopt;
  const auto& r = info_.subdevices[subdev].ranges;
  if (range >= r.size()) return std::nullopt;
  return r[range];
}

bool FakeComediDevice::valid(unsigned subdev, unsigned channel) const noexcept {
  return subdev < values_.size() && channel < values_[subdev].size();
}

Sample FakeComediDevice::value(unsigned subdev, unsigned channel) const {
  if (!valid(subdev, channel)) throw std::out_of_range("FakeComediDevice::value");
  return values_[subdev][channel];
}

void FakeComediDevice::set_value(unsigned subdev, unsigned channel, Sample v) {
  if (!valid(subdev, channel)) throw std::out_of_range("FakeComediDevice::set_value");
  values_[subdev][channel] = v;
}

int FakeComediDevice::do_insnlist(Insn* insns, unsigned n) noexcept {
  const unsigned list = lists_++;
  for (unsigned k = 0; k < n; ++k) {
    Insn& in = insns[k];
    const unsigned ch = chan_of(in.chanspec);
    if (fail_when) {
      if (const char* e = fail_when(in)) {
        error_ = e;
        return -1;
      }
    }
    if (!valid(in.subdev, ch) || in.data == nullptr || in.n == 0) {
      error_ = kInvalid;
      return -1;
    }
    const FakeSubdevice& s = info_.subdevices[in.subdev];
    if (in.insn != kInsnConfig && range_of(in.chanspec) >= s.ranges.size()) {
      error_ = kInvalid;  // the core's comedi_check_chanlist
      return -1;
    }
    Sample& v = values_[in.subdev][ch];
    switch (in.insn) {
      case kInsnRead: {
        Sample out = v;
        if (loopback_ && in.subdev == loop_ai_ && valid(loop_ao_, ch)) out = values_[loop_ao_][ch];
        for (unsigned i = 0; i < in.n; ++i) in.data[i] = out;
        break;
      }
      case kInsnWrite:
        for (unsigned i = 0; i < in.n; ++i) {
          if (in.data[i] > s.maxdata) {
            error_ = kInvalid;  // the core refuses samples beyond maxdata
            return -1;
          }
        }
        v = in.data[in.n - 1];
        break;
      case kInsnConfig:
        // s626_enc_insn_config: data[0] is the preload; DIO configs change nothing here.
        if (s.type == SubdeviceType::kCounter) v = in.data[0];
        break;
      case kInsnBits:
        if (in.n < 2) {
          error_ = kInvalid;
          return -1;
        }
        v = (in.data[1] >> ch) & 1u;
        break;
      default:
        error_ = kInvalid;
        return -1;
    }
    if (log_.size() < log_.capacity()) {
      log_.push_back(LoggedInsn{list, in.insn, in.n, in.subdev, ch, range_of(in.chanspec),
                                in.data[0], in.n > 1 ? in.data[1] : 0});
    }
  }
  error_ = "Success";
  return static_cast<int>(n);
}

}  // namespace armctl::comedi
