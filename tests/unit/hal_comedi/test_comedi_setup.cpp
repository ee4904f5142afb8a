// The Comedi backend's set-up against its fake device: the s626 counter sequence (config,
// preload, zero, then the first write after 0 V), the enable line, the generic profile, and
// the outputs-only set-up of armctld --zero-outputs.
#ifdef ARMCTL_HAVE_COMEDI
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "support/comedi_fixtures.h"

namespace armctl::comedi {
namespace {

using test::comedi_test_config;
using test::kCount;
using test::kDeg;
using test::make;
using test::rig_config;
using test::rig_config_with_enable;

TEST(ComediSetup, S626CounterSetUpIsConfigPreloadZeroThenWriteAfterZeroVolts) {
  FakeComediDevice f(s626_device_info());
  f.set_value(5, 0, 123456);  // counting since the driver attached
  f.set_value(5, 1, 0xfffff0);
  f.set_value(1, 0, 0x3000);  // whatever the last process left on the D/As
  f.set_value(1, 1, 0x0100);
  auto hal = make(rig_config(), f);

  const auto& log = f.log();
  ASSERT_EQ(log.size(), 8u);
  // List 0: 0 V first, before anything else touches the card.
  for (unsigned i = 0; i < 2; ++i) {
    EXPECT_EQ(log[i].list, 0u);
    EXPECT_EQ(log[i].insn, kInsnWrite);
    EXPECT_EQ(log[i].subdev, 1u);
    EXPECT_EQ(log[i].channel, i);
    EXPECT_EQ(log[i].data0, 0x1fffu);
  }
  // Lists 1 and 2: per counter, INSN_CONFIG with n = 1 and data[0] = 0, then INSN_WRITE of the
  // preload, in one list.
  for (unsigned i = 0; i < 2; ++i) {
    const LoggedInsn& cfg = log[2 + 2 * i];
    const LoggedInsn& wr = log[3 + 2 * i];
    EXPECT_EQ(cfg.list, 1 + i);
    EXPECT_EQ(cfg.insn, kInsnConfig);
    EXPECT_EQ(cfg.n, 1u);
    EXPECT_EQ(cfg.data0, 0u);
    EXPECT_EQ(cfg.subdev, 5u);
    EXPECT_EQ(cfg.channel, i);
    EXPECT_EQ(wr.list, 1 + i);
    EXPECT_EQ(wr.insn, kInsnWrite);
    EXPECT_EQ(wr.n, 1u);
    EXPECT_EQ(wr.data0, kS626Preload);
    EXPECT_EQ(wr.subdev, 5u);
    EXPECT_EQ(wr.channel, i);
  }
  // List 3: the first read, both counters in one list.
  EXPECT_EQ(log[6].list, 3u);
  EXPECT_EQ(log[6].insn, kInsnRead);
  EXPECT_EQ(log[7].insn, kInsnRead);
  EXPECT_EQ(log[7].list, 3u);

  EXPECT_EQ(f.value(5, 0), 0u);
  EXPECT_EQ(f.value(1, 0), 0x1fffu);
  EXPECT_EQ(f.value(1, 1), 0x1fffu);
  HalReading m;
  ASSERT_EQ(hal->read(m), HalStatus::kOk);
  EXPECT_EQ(m.counts[0], 0);
  EXPECT_EQ(m.counts[1], 0);
  EXPECT_DOUBLE_EQ(m.q(0), 45.0 * kDeg);
  EXPECT_DOUBLE_EQ(m.q(1), 90.0 * kDeg);
  EXPECT_FALSE(m.has_exact_qdot);
  EXPECT_EQ(hal->reference_posture(), Eigen::Vector2d(45.0 * kDeg, 90.0 * kDeg));
}

TEST(ComediSetup, EnableLineIsConfiguredAsOutputAndDrivenLow) {
  FakeComediDevice f(s626_device_info());
  f.set_value(2, 3, 1);
  ComediConfig c = rig_config_with_enable(ComediChannel{2, 3, 0, 1.0});
  auto hal = make(c, f);
  const auto& log = f.log();
  ASSERT_GE(log.size(), 4u);
  EXPECT_EQ(log[2].insn, kInsnConfig);
  EXPECT_EQ(log[2].subdev, 2u);
  EXPECT_EQ(log[2].channel, 3u);
  EXPECT_EQ(log[2].data0, kConfigDioOutput);
  EXPECT_EQ(log[3].insn, kInsnWrite);
  EXPECT_EQ(log[3].data0, 0u);
  EXPECT_EQ(f.value(2, 3), 0u);
}

TEST(ComediSetup, GenericProfileTakesTheFirstCodeAsThePreloadAndWritesItsZeroCode) {
  FakeComediDevice f(comedi_test_device_info());
  f.set_value(0, 2, 65530);
  f.set_value(0, 3, 3);
  auto hal = make(comedi_test_config(), f);
  for (const LoggedInsn& l : f.log()) EXPECT_NE(l.insn, kInsnConfig) << "no counter set-up";
  EXPECT_EQ(f.value(1, 0), 32768u);  // comedi_from_phys(0 V) on +-10 V, 16 bit
  EXPECT_EQ(f.value(1, 1), 32768u);
  HalReading m;
  ASSERT_EQ(hal->read(m), HalStatus::kOk);
  EXPECT_EQ(m.counts, (std::array<std::int64_t, 2>{0, 0}));
  // Through the 16-bit wrap both ways; joint 2 counts with sign -1.
  f.set_value(0, 2, 4);      // +10
  f.set_value(0, 3, 65533);  // -6
  ASSERT_EQ(hal->read(m), HalStatus::kOk);
  EXPECT_EQ(m.counts, (std::array<std::int64_t, 2>{10, -6}));
  EXPECT_NEAR(m.q(0), 45.0 * kDeg + 10 * kCount, 1e-12);
  EXPECT_NEAR(m.q(1), 90.0 * kDeg + 6 * kCount, 1e-12);
}

TEST(ComediSetup, OutputsOnlyZeroesAndDisablesButLeavesTheCountersAlone) {
  // armctld --zero-outputs: also safe beside a running daemon, whose counts must not jump.
  FakeComediDevice f(s626_device_info());
  f.set_value(5, 0, 4242);
  f.set_value(1, 0, 0x3000);
  f.set_value(2, 5, 1);
  ComediConfig c = rig_config_with_enable(ComediChannel{2, 5, 0, 1.0});
  auto hal = std::make_unique<ComediHal>(c, std::make_unique<test::BorrowedDevice>(f),
                                         SetupMode::kOutputsOnly);
  for (const LoggedInsn& l : f.log()) EXPECT_NE(l.subdev, 5u) << "touched the counters";
  EXPECT_EQ(f.value(5, 0), 4242u);
  EXPECT_EQ(f.value(1, 0), 0x1fffu);
  EXPECT_EQ(f.value(2, 5), 0u);
  HalReading m;
  EXPECT_EQ(hal->read(m), HalStatus::kReadFailed);
  EXPECT_EQ(hal->write_zero(), HalStatus::kOk);
  EXPECT_EQ(hal->set_enable(false), HalStatus::kOk);
}

}  // namespace
}  // namespace armctl::comedi
#endif  // ARMCTL_HAVE_COMEDI
