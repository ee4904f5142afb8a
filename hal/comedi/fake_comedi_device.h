// A Comedi device in memory, for tests of the backend without hardware: subdevices described
// by a DeviceInfo, one sample per channel (reads return it, writes set it, an INSN_CONFIG on a
// counter loads data[0] as the s626 driver does), every instruction logged, and failures
// injected per instruction. do_insnlist() allocates nothing once constructed (the log is
// reserved up front and stops growing when full).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "hal/comedi/comedi_device.h"

namespace armctl::comedi {

struct FakeSubdevice {
  SubdeviceType type = SubdeviceType::kUnused;
  int n_channels = 0;
  Sample maxdata = 0;
  std::vector<RangeInfo> ranges;
};

struct DeviceInfo {
  std::string driver = "s626";
  std::string board = "s626";
  std::vector<FakeSubdevice> subdevices;
};

// The Sensoray 626 as the stock driver presents it (docs/rig.md, "Wiring"; s626.c's auto_attach).
[[nodiscard]] DeviceInfo s626_device_info();
// The comedi_test driver: 0 AI and 1 AO, 8 channels, 16 bit, ranges +-10 V and +-5 V.
[[nodiscard]] DeviceInfo comedi_test_device_info();

struct LoggedInsn {
  unsigned list = 0;  // which do_insnlist call (0, 1, ...)
  std::uint32_t insn = 0;
  std::uint32_t n = 0;
  unsigned subdev = 0;
  unsigned channel = 0;
  unsigned range = 0;
  Sample data0 = 0;  // data[0] as passed in (writes, configs) or as returned (reads)
  Sample data1 = 0;
};

class FakeComediDevice final : public ComediDevice {
 public:
  explicit FakeComediDevice(DeviceInfo info);

  std::string driver_name() const override { return info_.driver; }
  std::string board_name() const override { return info_.board; }
  int n_subdevices() const override { return static_cast<int>(info_.subdevices.size()); }
  SubdeviceType subdevice_type(unsigned subdev) const override;
  int n_channels(unsigned subdev) const override;
  Sample maxdata(unsigned subdev, unsigned channel) const override;
  int n_ranges(unsigned subdev, unsigned channel) const override;
  std::optional<RangeInfo> range(unsigned subdev, unsigned channel, unsigned range) const override;
  int do_insnlist(Insn* insns, unsigned n) noexcept override;
  const char* error_text() const noexcept override { return error_; }

  // The sample a channel holds (counter value, AI code, last AO code, DIO line).
  [[nodiscard]] Sample value(unsigned subdev, unsigned channel) const;
  void set_value(unsigned subdev, unsigned channel, Sample v);

  // comedi_test's ao_loopbacks: an INSN_READ of channel k of `ai` returns channel k of `ao`.
  void set_loopback(unsigned ai, unsigned ao) {
    loopback_ = true;
    loop_ai_ = ai;
    loop_ao_ = ao;
  }

  // Called for each instruction before it runs: a non-null text makes it (and so the list)
  // fail with that error text; earlier instructions of the list have run, as in the kernel.
  std::function<const char*(const Insn&)> fail_when;

  [[nodiscard]] const std::vector<LoggedInsn>& log() const { return log_; }
  void clear_log() { log_.clear(); }
  [[nodiscard]] unsigned lists_run() const { return lists_; }

 private:
  [[nodiscard]] bool valid(unsigned subdev, unsigned channel) const noexcept;

  DeviceInfo info_;
  std::vector<std::vector<Sample>> values_;
  std::vector<LoggedInsn> log_;
  unsigned lists_ = 0;
  bool loopback_ = false;
  unsigned loop_ai_ = 0, loop_ao_ = 0;
  const char* error_ = "Success";
};

}  // namespace armctl::comedi
