// The device seam on libcomedi: the only file of the backend that includes comedilib.h.
#include "hal/comedi/comedi_device.h"

#include <comedilib.h>

#include <cstddef>

namespace armctl::comedi {

// The seam restates comedi.h; the kernel reads our Insn list as comedi_insn.
static_assert(kInsnRead == INSN_READ && kInsnWrite == INSN_WRITE && kInsnBits == INSN_BITS &&
              kInsnConfig == INSN_CONFIG);
static_assert(kConfigDioOutput == INSN_CONFIG_DIO_OUTPUT);
static_assert(static_cast<int>(SubdeviceType::kAi) == COMEDI_SUBD_AI &&
              static_cast<int>(SubdeviceType::kAo) == COMEDI_SUBD_AO &&
              static_cast<int>(SubdeviceType::kDio) == COMEDI_SUBD_DIO &&
              static_cast<int>(SubdeviceType::kDo) == COMEDI_SUBD_DO &&
              static_cast<int>(SubdeviceType::kCounter) == COMEDI_SUBD_COUNTER &&
              static_cast<int>(SubdeviceType::kPwm) == COMEDI_SUBD_PWM);
static_assert(sizeof(Insn) == sizeof(comedi_insn) && alignof(Insn) == alignof(comedi_insn));
static_assert(offsetof(Insn, insn) == offsetof(comedi_insn, insn) &&
              offsetof(Insn, n) == offsetof(comedi_insn, n) &&
              offsetof(Insn, data) == offsetof(comedi_insn, data) &&
              offsetof(Insn, subdev) == offsetof(comedi_insn, subdev) &&
              offsetof(Insn, chanspec) == offsetof(comedi_insn, chanspec));
static_assert(sizeof(Sample) == sizeof(lsampl_t));
static_assert(chanspec(7, 3, 2) == CR_PACK(7, 3, 2));
static_assert(static_cast<int>(RangeUnit::kVolt) == UNIT_volt &&
              static_cast<int>(RangeUnit::kMilliamp) == UNIT_mA &&
              static_cast<int>(RangeUnit::kNone) == UNIT_none);

namespace {

class LibComediDevice final : public ComediDevice {
 public:
  explicit LibComediDevice(comedi_t* it) : it_(it) {}
  ~LibComediDevice() override { comedi_close(it_); }

  std::string driver_name() const override {
    const char* s = comedi_get_driver_name(it_);
    return s ? s : "?";
  }
  std::string board_name() const override {
    const char* s = comedi_get_board_name(it_);
    return s ? s : "?";
  }
  int n_subdevices() const override { return comedi_get_n_subdevices(it_); }
  SubdeviceType subdevice_type(unsigned subdev) const override {
    return static_cast<SubdeviceType>(comedi_get_subdevice_type(it_, subdev));
  }
  int n_channels(unsigned subdev) const override { return comedi_get_n_channels(it_, subdev); }
  Sample maxdata(unsigned subdev, unsigned channel) const override {
    return comedi_get_maxdata(it_, subdev, channel);
  }
  int n_ranges(unsigned subdev, unsigned channel) const override {
    return comedi_get_n_ranges(it_, subdev, channel);
  }
  std::optional<RangeInfo> range(unsigned subdev, unsigned channel, unsigned range) const override {
    const comedi_range* r = comedi_get_range(it_, subdev, channel, range);
    if (!r) return std::nullopt;
    return RangeInfo{r->min, r->max, static_cast<RangeUnit>(r->unit & 0xff)};
  }

  int do_insnlist(Insn* insns, unsigned n) noexcept override {
    comedi_insnlist list{n, reinterpret_cast<comedi_insn*>(insns)};
    return comedi_do_insnlist(it_, &list);
  }
  const char* error_text() const noexcept override { return comedi_strerror(comedi_errno()); }

 private:
  comedi_t* it_;
};

}  // namespace

std::unique_ptr<ComediDevice> open_libcomedi(const std::string& path, std::string& error) {
  comedi_t* it = comedi_open(path.c_str());
  if (!it) {
    error = comedi_strerror(comedi_errno());
    return nullptr;
  }
  return std::make_unique<LibComediDevice>(it);
}

}  // namespace armctl::comedi
