// The Comedi backend's set-up errors against its fake device: one clear line each, for the
// configuration, the board's properties and the device's failures.
#ifdef ARMCTL_HAVE_COMEDI
#include <gtest/gtest.h>

#include <string>

#include "support/comedi_fixtures.h"

namespace armctl::comedi {
namespace {

using test::comedi_test_config;
using test::rig_config;
using test::rig_config_with_enable;
using test::setup_error;

TEST(ComediSetupErrors, EveryMessage) {
  struct Case {
    const char* what;
    std::function<void(ComediConfig&)> change;
    const char* board;  // which fake: "s626" or "comedi_test"
    std::string expected;
  };
  const std::vector<Case> cases = {
      {"subdevice beyond the device", [](ComediConfig& c) { c.encoders[1].subdevice = 7; }, "s626",
       "hal.comedi.encoders[1]: subdevice 7 does not exist (the device has 6 subdevices, 0..5)"},
      {"encoder on the D/A subdevice", [](ComediConfig& c) { c.encoders[0].subdevice = 1; }, "s626",
       "hal.comedi.encoders[0]: subdevice 1 is an analog output (ao), expected a counter"},
      {"encoder channel out of range", [](ComediConfig& c) { c.encoders[1].channel = 7; }, "s626",
       "hal.comedi.encoders[1]: subdevice 5 has 6 channels, channel 7 requested"},
      {"the driver's counters 4 and 5", [](ComediConfig& c) { c.encoders[0].channel = 4; }, "s626",
       "hal.comedi.encoders[0]: counter channels 4 and 5 (1B, 2B) serve the s626 driver's "
       "analog-input timing; wire the encoders to counter channels 0..3 (normally 0 and 1)"},
      {"both encoders on one channel", [](ComediConfig& c) { c.encoders[1].channel = 0; }, "s626",
       "hal.comedi.encoders[1]: subdevice 5 channel 0 is also hal.comedi.encoders[0]"},
      {"D/A on a counter", [](ComediConfig& c) { c.dacs[0].subdevice = 5; }, "s626",
       "hal.comedi.dacs[0]: subdevice 5 is a counter, expected an analog output"},
      {"D/A channel out of range", [](ComediConfig& c) { c.dacs[1].channel = 4; }, "s626",
       "hal.comedi.dacs[1]: subdevice 1 has 4 channels, channel 4 requested"},
      {"D/A range out of range (s626)", [](ComediConfig& c) { c.dacs[0].range = 1; }, "s626",
       "hal.comedi.dacs[0]: subdevice 1 channel 0 has 1 range (0), range 1 requested"},
      {"both D/As on one channel", [](ComediConfig& c) { c.dacs[1].channel = 0; }, "s626",
       "hal.comedi.dacs[1]: subdevice 1 channel 0 is also hal.comedi.dacs[0]"},
      {"voltage limit beyond the range", [](ComediConfig& c) { c.dac_limit_V[0] = 12.0; }, "s626",
       "hal.comedi.dacs[0].limit_V: 12 V exceeds range 0 of subdevice 1 channel 0 (-10 V .. 10 "
       "V)"},
      {"enable on a counter",
       [](ComediConfig& c) {
         c.has_enable = true;
         c.enable = ComediChannel{5, 0, 0, 1.0};
       },
       "s626",
       "hal.comedi.enable: subdevice 5 is a counter, expected a digital output or digital I/O"},
      {"enable line out of range",
       [](ComediConfig& c) {
         c.has_enable = true;
         c.enable = ComediChannel{2, 16, 0, 1.0};
       },
       "s626", "hal.comedi.enable: subdevice 2 has 16 channels, channel 16 requested"},
      {"board s626 on another driver", [](ComediConfig& c) { c.board = ComediBoard::kS626; },
       "comedi_test",
       "hal.comedi.board: s626, but /dev/comedi0 is driven by comedi_test (board comedi_test); "
       "use board: generic for boards other than the Sensoray 626"},
      {"generic encoder on the D/A", [](ComediConfig& c) { c.encoders[0].subdevice = 1; },
       "comedi_test",
       "hal.comedi.encoders[0]: subdevice 1 is an analog output (ao), expected a counter or an "
       "analog input"},
      {"generic subdevice beyond the device", [](ComediConfig& c) { c.dacs[0].subdevice = 2; },
       "comedi_test",
       "hal.comedi.dacs[0]: subdevice 2 does not exist (the device has 2 subdevices, 0..1)"},
      {"generic channel out of range", [](ComediConfig& c) { c.encoders[1].channel = 8; },
       "comedi_test", "hal.comedi.encoders[1]: subdevice 0 has 8 channels, channel 8 requested"},
      {"generic D/A on the analog input", [](ComediConfig& c) { c.dacs[1].subdevice = 0; },
       "comedi_test",
       "hal.comedi.dacs[1]: subdevice 0 is an analog input (ai), expected an analog output"},
      {"generic range out of range", [](ComediConfig& c) { c.dacs[0].range = 2; }, "comedi_test",
       "hal.comedi.dacs[0]: subdevice 1 channel 0 has 2 ranges (0..1), range 2 requested"},
      {"generic limit beyond the +-5 V range",
       [](ComediConfig& c) {
         c.dacs[1].range = 1;
         c.dac_limit_V[1] = 10.0;
       },
       "comedi_test",
       "hal.comedi.dacs[1].limit_V: 10 V exceeds range 1 of subdevice 1 channel 1 (-5 V .. 5 V)"},
  };
  for (const Case& k : cases) {
    const bool s626 = std::string(k.board) == "s626";
    ComediConfig c = s626 ? rig_config() : comedi_test_config();
    k.change(c);
    EXPECT_EQ(setup_error(c, s626 ? s626_device_info() : comedi_test_device_info()), k.expected)
        << k.what;
  }
}

TEST(ComediSetupErrors, BoardPropertiesTheProfileRelieson) {
  DeviceInfo narrow = s626_device_info();
  narrow.subdevices[5].maxdata = 0xffff;
  EXPECT_EQ(setup_error(rig_config(), narrow),
            "hal.comedi.encoders[0]: board s626 expects a 24-bit counter (maxdata 0xffffff), "
            "subdevice 5 channel 0 has maxdata 0xffff");
  DeviceInfo dac12 = s626_device_info();
  dac12.subdevices[1].maxdata = 0xfff;
  EXPECT_EQ(setup_error(rig_config(), dac12),
            "hal.comedi.dacs[0]: board s626 expects a 14-bit D/A (maxdata 0x3fff), subdevice 1 "
            "channel 0 has maxdata 0xfff");
  DeviceInfo unipolar = comedi_test_device_info();
  unipolar.subdevices[1].ranges = {{0.0, 10.0, RangeUnit::kVolt}};
  EXPECT_EQ(setup_error(comedi_test_config(), unipolar),
            "hal.comedi.dacs[0]: range 0 of subdevice 1 channel 0 (0 V .. 10 V) is not bipolar; "
            "the amplifiers need both signs");
  DeviceInfo current = comedi_test_device_info();
  current.subdevices[1].ranges = {{-20.0, 20.0, RangeUnit::kMilliamp}};
  EXPECT_EQ(setup_error(comedi_test_config(), current),
            "hal.comedi.dacs[0]: range 0 of subdevice 1 channel 0 (-20 V .. 20 V) is not in "
            "volts");
}

TEST(ComediSetupErrors, DeviceFailuresDuringSetUpNameTheStepAndTheComediError) {
  FakeComediDevice f(s626_device_info());
  f.fail_when = [](const Insn& i) -> const char* {
    return i.insn == kInsnConfig && i.subdev == 5 ? "Invalid argument" : nullptr;
  };
  EXPECT_EQ(setup_error(rig_config(), f),
            "hal.comedi.encoders[0]: counter set-up (INSN_CONFIG, INSN_WRITE preload 0) on "
            "subdevice 5 channel 0 failed: Invalid argument");
  f.fail_when = [](const Insn& i) -> const char* {
    return i.insn == kInsnWrite && i.subdev == 1 ? "Input/output error" : nullptr;
  };
  EXPECT_EQ(setup_error(rig_config(), f),
            "hal.comedi.dacs: writing 0 V failed: Input/output error");
  f.fail_when = [](const Insn& i) -> const char* {
    return i.insn == kInsnRead ? "Connection timed out" : nullptr;
  };
  EXPECT_EQ(setup_error(rig_config(), f),
            "hal.comedi.encoders: the first read failed: Connection timed out");
  ComediConfig c = rig_config_with_enable(ComediChannel{2, 1, 0, 1.0});
  f.fail_when = [](const Insn& i) -> const char* {
    return i.insn == kInsnConfig && i.subdev == 2 ? "Operation not permitted" : nullptr;
  };
  EXPECT_EQ(setup_error(c, f),
            "hal.comedi.enable: configuring subdevice 2 channel 1 as an output failed: Operation "
            "not permitted");
}

TEST(ComediSetupErrors, MissingDeviceThroughLibcomedi) {
  ComediConfig c = rig_config();
  c.device = "/nonexistent/comedi9";
  try {
    (void)make_comedi_hal(c);
    FAIL() << "opened a device that does not exist";
  } catch (const HalError& e) {
    EXPECT_STREQ(e.what(),
                 "cannot open /nonexistent/comedi9: No such file or directory (is the s626 "
                 "module loaded? is this user in group iocard?)");
  }
}

}  // namespace
}  // namespace armctl::comedi
#endif  // ARMCTL_HAVE_COMEDI
