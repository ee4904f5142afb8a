// The plant emulator against a fake comedi_test device: the D/A codes read back through the
// wiring's signs, the encoder codes written as base + counts wrapped modulo maxdata + 1, the
// catch-up after a late wake-up bounded by max_catch_up, I/O errors counted, bad base codes
// refused.
#ifdef ARMCTL_HAVE_COMEDI
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <stdexcept>

#include "hal/comedi/fake_comedi_device.h"
#include "hal/comedi/plant_emulator.h"

namespace armctl::comedi {
namespace {

constexpr unsigned kAo = 1;  // comedi_test's AO subdevice: the D/As and the encoder codes
constexpr Sample kFullScale = 0xffff;

// hal.comedi of config/comedi-test.yaml: encoder 2 and D/A 2 wired with a negative sign.
ComediConfig emulated_comedi() {
  ComediConfig c;
  c.board = ComediBoard::kGeneric;
  c.encoders = {ComediChannel{0, 2, 0, 1.0}, ComediChannel{0, 3, 0, -1.0}};
  c.dacs = {ComediChannel{1, 0, 0, 1.0}, ComediChannel{1, 1, 0, -1.0}};
  return c;
}

struct EmulatorOnFake {
  explicit EmulatorOnFake(const PlantEmulatorOptions& options = {}) {
    auto device = std::make_unique<FakeComediDevice>(comedi_test_device_info());
    fake = device.get();
    emulator = std::make_unique<PlantEmulator>(emulated_comedi(), SimPlantParams{}, 1e-3,
                                               std::move(device), options);
  }
  [[nodiscard]] Sample encoder_code(unsigned joint) const { return fake->value(kAo, 2 + joint); }
  FakeComediDevice* fake = nullptr;  // owned by the emulator
  std::unique_ptr<PlantEmulator> emulator;
};

// The count the emulator should write for joint i: (q - q0) / delta through the wiring's sign,
// rounded, delta = 2 pi / 2000.
std::int64_t expected_count(const PlantEmulator& e, int i, double sign) {
  const double q0 = (i == 0 ? 45.0 : 90.0) * M_PI / 180.0;
  return static_cast<std::int64_t>(
      std::floor((e.plant().q()(i) - q0) / (2.0 * M_PI / 2000.0) * sign + 0.5));
}

TEST(PlantEmulator, WritesTheBaseCodesAtTheEncodersZeroCount) {
  EmulatorOnFake rig;
  ASSERT_TRUE(rig.emulator->encode_counts());
  EXPECT_EQ(rig.encoder_code(0), 65530u);
  EXPECT_EQ(rig.encoder_code(1), 3u);
}

TEST(PlantEmulator, AppliesTheDacVoltagesThroughTheWiringSigns) {
  EmulatorOnFake rig;
  rig.fake->set_value(kAo, 0, kFullScale);  // +10 V, sign +1
  rig.fake->set_value(kAo, 1, 0);           // -10 V, sign -1: +10 V at the amplifier
  ASSERT_TRUE(rig.emulator->catch_up_to(1, 20));
  EXPECT_NEAR(rig.emulator->plant().applied_u()(0), 10.0, 1e-3);
  EXPECT_NEAR(rig.emulator->plant().applied_u()(1), 10.0, 1e-3);
}

TEST(PlantEmulator, EncoderCodesFollowThePlantWrappedModuloMaxdataPlusOne) {
  PlantEmulatorOptions options;
  options.base_codes = "65535,0";  // any count off zero crosses the wrap one way or the other
  EmulatorOnFake rig(options);
  rig.fake->set_value(kAo, 0, kFullScale);
  rig.fake->set_value(kAo, 1, kFullScale);
  for (std::int64_t k = 1; k <= 200; ++k) ASSERT_TRUE(rig.emulator->catch_up_to(k, 20));
  const PlantEmulator& e = *rig.emulator;
  const std::int64_t c0 = expected_count(e, 0, 1.0), c1 = expected_count(e, 1, -1.0);
  ASSERT_NE(c0, 0);
  ASSERT_NE(c1, 0);
  EXPECT_EQ(e.counts()[0], c0);
  EXPECT_EQ(e.counts()[1], c1);
  EXPECT_EQ(rig.encoder_code(0), static_cast<Sample>(((65535 + c0) % 65536 + 65536) % 65536));
  EXPECT_EQ(rig.encoder_code(1), static_cast<Sample>(((0 + c1) % 65536 + 65536) % 65536));
  // From 65535 up past the top, or from 0 down below the bottom: one wrap each way at most.
  EXPECT_EQ(e.wraps_up()[0] + e.wraps_down()[0], c0 > 0 ? 1 : 0);
  EXPECT_EQ(e.wraps_up()[1] + e.wraps_down()[1], c1 < 0 ? 1 : 0);
}

TEST(PlantEmulator, CatchesUpOnElapsedPeriodsAtMostMaxCatchUpAtOnce) {
  EmulatorOnFake rig;
  PlantEmulator& e = *rig.emulator;
  ASSERT_TRUE(e.catch_up_to(1, 20));
  EXPECT_EQ(e.stepped(), 1);
  EXPECT_EQ(e.late_steps(), 0);
  ASSERT_TRUE(e.catch_up_to(5, 20));  // woke 3 periods late
  EXPECT_EQ(e.stepped(), 5);
  EXPECT_EQ(e.late_steps(), 3);
  ASSERT_TRUE(e.catch_up_to(100, 20));  // 95 elapsed: 20 stepped, 75 dropped
  EXPECT_EQ(e.stepped(), 25);
  EXPECT_EQ(e.dropped(), 75);
  EXPECT_EQ(e.late_steps(), 3 + 19);
  ASSERT_TRUE(e.catch_up_to(101, 20));  // on time again
  EXPECT_EQ(e.stepped(), 26);
  EXPECT_EQ(e.late_steps(), 22);
}

TEST(PlantEmulator, AFailedDacReadIsAnIoErrorAndStepsNothing) {
  EmulatorOnFake rig;
  rig.fake->fail_when = [](const Insn& insn) -> const char* {
    return insn.insn == kInsnRead ? "read failed" : nullptr;
  };
  EXPECT_FALSE(rig.emulator->catch_up_to(3, 20));
  EXPECT_EQ(rig.emulator->io_errors(), 1);
  EXPECT_EQ(rig.emulator->stepped(), 0);
  rig.fake->fail_when = [](const Insn& insn) -> const char* {
    return insn.insn == kInsnWrite ? "write failed" : nullptr;
  };
  EXPECT_TRUE(rig.emulator->catch_up_to(3, 20));  // stepped, but the codes did not go out
  EXPECT_EQ(rig.emulator->io_errors(), 2);
  EXPECT_EQ(rig.emulator->stepped(), 3);
}

TEST(PlantEmulator, RefusesBaseCodesThatAreNotTwoCodesWithinMaxdata) {
  for (const char* bad : {"65536,0", "1,65536", "1", "1,2,3", "1,2x", "a,b"}) {
    PlantEmulatorOptions options;
    options.base_codes = bad;
    EXPECT_THROW(EmulatorOnFake{options}, std::invalid_argument) << bad;
  }
  PlantEmulatorOptions options;
  options.base_codes = "0,65535";
  EXPECT_NO_THROW(EmulatorOnFake{options});
}

TEST(PlantEmulator, RunEndsAtItsDurationOrWhenAStopIsAsked) {
  EmulatorOnFake stopped;
  stopped.emulator->run(0.0, 20, [] { return true; });
  EXPECT_EQ(stopped.emulator->stepped(), 0);
  EmulatorOnFake timed;
  timed.emulator->run(0.02, 20, [] { return false; });
  // The wake-up at 20 ms ends the run before stepping: at most the 19 periods before it.
  EXPECT_LE(timed.emulator->stepped(), 19);
  EXPECT_EQ(timed.emulator->dropped(), 0);  // 19 periods never exceed max_catch_up (20)
  EXPECT_EQ(timed.emulator->io_errors(), 0);
}

}  // namespace
}  // namespace armctl::comedi
#endif
