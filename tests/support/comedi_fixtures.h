// The Comedi backend's unit tests' fixtures: the fake device lent to a backend, the two
// shipped hal.comedi sections, and set-up errors as text. Include under ARMCTL_HAVE_COMEDI.
#pragma once

#include <cmath>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "hal/comedi/comedi_hal.h"
#include "hal/comedi/fake_comedi_device.h"

namespace armctl::test {

inline constexpr double kDeg = M_PI / 180.0;
inline constexpr double kCount = 2.0 * M_PI / 2000.0;  // one count at 2000 counts/rev [rad]

// Hands the backend a device it owns while the test keeps the fake to inspect, also after the
// backend is gone; after_insnlist (if given) sees the fake after every instruction list.
class BorrowedDevice final : public comedi::ComediDevice {
 public:
  explicit BorrowedDevice(comedi::FakeComediDevice& f,
                          std::function<void(const comedi::FakeComediDevice&)> after_insnlist = {})
      : f_(f), after_insnlist_(std::move(after_insnlist)) {}
  std::string driver_name() const override { return f_.driver_name(); }
  std::string board_name() const override { return f_.board_name(); }
  int n_subdevices() const override { return f_.n_subdevices(); }
  comedi::SubdeviceType subdevice_type(unsigned s) const override { return f_.subdevice_type(s); }
  int n_channels(unsigned s) const override { return f_.n_channels(s); }
  comedi::Sample maxdata(unsigned s, unsigned c) const override { return f_.maxdata(s, c); }
  int n_ranges(unsigned s, unsigned c) const override { return f_.n_ranges(s, c); }
  std::optional<comedi::RangeInfo> range(unsigned s, unsigned c, unsigned r) const override {
    return f_.range(s, c, r);
  }
  int do_insnlist(comedi::Insn* insns, unsigned n) noexcept override {
    const int r = f_.do_insnlist(insns, n);
    if (after_insnlist_) after_insnlist_(f_);
    return r;
  }
  const char* error_text() const noexcept override { return f_.error_text(); }

 private:
  comedi::FakeComediDevice& f_;
  std::function<void(const comedi::FakeComediDevice&)> after_insnlist_;
};

// hal.comedi of config/rig.yaml.
inline ComediConfig rig_config() {
  ComediConfig c;
  c.device = "/dev/comedi0";
  c.board = ComediBoard::kS626;
  c.encoders = {ComediChannel{5, 0, 0, 1.0}, ComediChannel{5, 1, 0, 1.0}};
  c.encoder_counts_per_rev = {2000, 2000};
  c.encoder_q0_deg = {45.0, 90.0};
  c.dacs = {ComediChannel{1, 0, 0, 1.0}, ComediChannel{1, 1, 0, 1.0}};
  return c;
}

// rig_config() with an amplifier enable line.
inline ComediConfig rig_config_with_enable(const ComediChannel& enable) {
  ComediConfig c = rig_config();
  c.has_enable = true;
  c.enable = enable;
  return c;
}

// hal.comedi of config/comedi-test.yaml.
inline ComediConfig comedi_test_config() {
  ComediConfig c;
  c.board = ComediBoard::kGeneric;
  c.encoders = {ComediChannel{0, 2, 0, 1.0}, ComediChannel{0, 3, 0, -1.0}};
  c.encoder_q0_deg = {45.0, 90.0};
  c.dacs = {ComediChannel{1, 0, 0, 1.0}, ComediChannel{1, 1, 0, -1.0}};
  return c;
}

inline std::unique_ptr<comedi::ComediHal> make(const ComediConfig& c, comedi::FakeComediDevice& f) {
  return std::make_unique<comedi::ComediHal>(c, std::make_unique<BorrowedDevice>(f));
}

// The set-up error for a configuration on a device, or "" if set-up succeeds.
inline std::string setup_error(const ComediConfig& c, comedi::FakeComediDevice& f) {
  try {
    (void)make(c, f);
  } catch (const HalError& e) {
    return e.what();
  }
  return "";
}

inline std::string setup_error(const ComediConfig& c,
                               comedi::DeviceInfo info = comedi::s626_device_info()) {
  comedi::FakeComediDevice f(std::move(info));
  return setup_error(c, f);
}

}  // namespace armctl::test
