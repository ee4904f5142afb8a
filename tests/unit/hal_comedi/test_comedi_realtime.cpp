// The Comedi backend's real-time half against its fake device: one instruction list per read
// and per write without allocation, unwrapping, signs and offsets, the voltage limit, the
// enable line and the heartbeat, and failures as a status with comedi's text.
#ifdef ARMCTL_HAVE_COMEDI
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "support/alloc_counter.h"
#include "support/comedi_fixtures.h"

namespace armctl::comedi {
namespace {

using test::kCount;
using test::kDeg;
using test::make;
using test::rig_config;
using test::rig_config_with_enable;

TEST(ComediRealtime, ReadUnwrapsTwentyFourBitCountsWithSignAndOffset) {
  FakeComediDevice f(s626_device_info());
  ComediConfig c = rig_config();
  c.encoders[1].sign = -1.0;
  c.encoder_q0_deg = {-30.0, 120.0};
  c.encoder_counts_per_rev = {2000, 8000};
  auto hal = make(c, f);
  HalReading m;
  f.set_value(5, 0, 0xffffff);  // one count back from the preload
  f.set_value(5, 1, 0xffff00);  // 256 back
  ASSERT_EQ(hal->read(m), HalStatus::kOk);
  EXPECT_EQ(m.counts[0], -1);
  EXPECT_EQ(m.counts[1], -256);
  EXPECT_NEAR(m.q(0), -30.0 * kDeg - kCount, 1e-12);
  EXPECT_NEAR(m.q(1), 120.0 * kDeg + 256 * 2 * M_PI / 8000, 1e-12);  // sign -1
  // Forward again through the wrap: no jump either way.
  f.set_value(5, 0, 0x000007);
  f.set_value(5, 1, 0x000100);
  ASSERT_EQ(hal->read(m), HalStatus::kOk);
  EXPECT_EQ(m.counts[0], 7);
  EXPECT_EQ(m.counts[1], 256);
  // Ten revolutions forward in 1000-count steps: the 64-bit total keeps counting.
  for (int k = 1; k <= 20; ++k) {
    f.set_value(5, 0, static_cast<Sample>((7 + 1000 * k) & 0xffffff));
    ASSERT_EQ(hal->read(m), HalStatus::kOk);
  }
  EXPECT_EQ(m.counts[0], 20007);
  EXPECT_NEAR(m.q(0), -30.0 * kDeg + 20007 * kCount, 1e-9);
}

TEST(ComediRealtime, OneInstructionListPerCallAndNoAllocation) {
  ARMCTL_SKIP_IF_ALLOCATIONS_UNCOUNTED();
  FakeComediDevice f(s626_device_info());
  ComediConfig c = rig_config_with_enable(ComediChannel{2, 0, 0, 1.0});
  auto hal = make(c, f);
  HalReading m;
  const Eigen::Vector2d u(1.5, -2.0);
  (void)hal->read(m);  // warm-up
  const unsigned lists = f.lists_run();
  const std::size_t before = test::allocations_on_this_thread();
  for (int i = 0; i < 1000; ++i) {
    (void)hal->read(m);
    (void)hal->write(u);
    (void)hal->write_zero();
    (void)hal->set_enable(i % 2 == 0);
  }
  EXPECT_EQ(test::allocations_on_this_thread(), before);
  EXPECT_EQ(f.lists_run() - lists, 4000u);
}

TEST(ComediRealtime, WriteCodesWithSignAndVoltageLimit) {
  FakeComediDevice f(s626_device_info());
  ComediConfig c = rig_config();
  c.dacs[1].sign = -1.0;
  c.dac_limit_V = {0.0, 4.0};
  auto hal = make(c, f);
  ASSERT_EQ(hal->write(Eigen::Vector2d(10.0 / 0x1fff * 100, 2.0)), HalStatus::kOk);
  EXPECT_EQ(f.value(1, 0), 0x1fffu + 100);
  EXPECT_EQ(f.value(1, 1), 0x1fffu - 1638);  // -2 V: round(2 * 8191 / 10) steps below 0x1fff
  ASSERT_EQ(hal->write(Eigen::Vector2d(-12.0, -9.0)), HalStatus::kOk);
  EXPECT_EQ(f.value(1, 0), 0u);              // -10 V, the range's end
  EXPECT_EQ(f.value(1, 1), 0x1fffu + 3276);  // +4 V: limit_V after sign
  EXPECT_EQ(hal->dac_codes(), (std::array<Sample, 2>{0u, 0x1fffu + 3276}));
  ASSERT_EQ(hal->write_zero(), HalStatus::kOk);
  EXPECT_EQ(f.value(1, 0), 0x1fffu);
  EXPECT_EQ(f.value(1, 1), 0x1fffu);
}

TEST(ComediRealtime, NonFiniteCommandWritesZeroAndReportsAnError) {
  FakeComediDevice f(s626_device_info());
  auto hal = make(rig_config(), f);
  ASSERT_EQ(hal->write(Eigen::Vector2d(3.0, 3.0)), HalStatus::kOk);
  EXPECT_EQ(hal->write(Eigen::Vector2d(NAN, 3.0)), HalStatus::kWriteFailed);
  EXPECT_EQ(f.value(1, 0), 0x1fffu);
  EXPECT_STREQ(hal->last_error(), "D/A write: non-finite command (0 V written)");
}

TEST(ComediRealtime, EnableLineFollowsSetEnable) {
  FakeComediDevice f(s626_device_info());
  ComediConfig c = rig_config_with_enable(ComediChannel{3, 15, 0, 1.0});
  auto hal = make(c, f);
  ASSERT_EQ(hal->set_enable(true), HalStatus::kOk);
  EXPECT_EQ(f.value(3, 15), 1u);
  ASSERT_EQ(hal->set_enable(false), HalStatus::kOk);
  EXPECT_EQ(f.value(3, 15), 0u);
}

// The heartbeat for an external hardware watchdog: one edge per tick while the outputs are
// live (Running, Stopping), in the same instruction list as the D/As; still in Ready and in
// Fault, and still when nothing ticks (a hung PC: nothing writes at all).
TEST(ComediRealtime, HeartbeatTogglesOnlyWhileTheOutputsAreLive) {
  const ConfigResult r = load_config(std::string(ARMCTL_SOURCE_DIR) + "/config/rig.yaml");
  ASSERT_TRUE(r.config);
  Config cfg = *r.config;
  cfg.hal.comedi.has_heartbeat = true;
  cfg.hal.comedi.heartbeat = ComediChannel{2, 0, 0, 1.0};
  cfg.limits.encoder_frozen_s = 60.0;      // the fake's encoders never move
  cfg.run.approach = ApproachMode::kNone;  // Running from the first tick
  cfg.run.max_start_offset_m = 0.17;       // from q(0), 160 mm off the circle's start
  FakeComediDevice f(s626_device_info());
  auto hal = make(cfg.hal.comedi, f);
  EXPECT_EQ(f.value(2, 0), 0u) << "driven low at set-up";
  ControlCore core(cfg, *hal);
  core.prime();
  TickRecord rec;
  std::uint64_t k = 0;
  const auto run = [&](int ticks) {
    std::vector<unsigned> levels;
    for (int i = 0; i < ticks; ++i) {
      core.tick(k++, rec);
      levels.push_back(f.value(2, 0));
    }
    return levels;
  };
  std::vector<unsigned> ready = run(20);
  EXPECT_TRUE(std::all_of(ready.begin(), ready.end(), [](unsigned v) { return v == 0; }))
      << "toggled in Ready";
  core.command(Command::kStart);
  std::vector<unsigned> running = run(50);
  ASSERT_EQ(rec.state, LoopState::kRunning);
  for (std::size_t i = 1; i < running.size(); ++i) {
    EXPECT_NE(running[i], running[i - 1]) << "no edge at running tick " << i;
  }
  core.command(Command::kStopRelease);
  (void)run(700);  // Stopping, Releasing (still live: toggling), then Ready
  ASSERT_EQ(rec.state, LoopState::kReady);
  std::vector<unsigned> after = run(20);
  EXPECT_TRUE(std::all_of(after.begin(), after.end(), [&](unsigned v) { return v == after[0]; }))
      << "toggled after the stop";
  core.command(Command::kStart);
  (void)run(10);
  core.raise_fault(FaultCode::kOverrun);
  (void)run(1);
  ASSERT_EQ(rec.state, LoopState::kFault);
  std::vector<unsigned> fault = run(20);
  EXPECT_TRUE(std::all_of(fault.begin(), fault.end(), [&](unsigned v) { return v == fault[0]; }))
      << "toggled in Fault";
}

TEST(ComediSetupErrors, TheHeartbeatIsADigitalOutputOfItsOwn) {
  FakeComediDevice f(s626_device_info());
  ComediConfig c = rig_config_with_enable(ComediChannel{3, 15, 0, 1.0});
  c.has_heartbeat = true;
  c.heartbeat = ComediChannel{3, 15, 0, 1.0};
  try {
    (void)make(c, f);
    ADD_FAILURE() << "the heartbeat on the enable line was accepted";
  } catch (const HalError& e) {
    EXPECT_NE(std::string(e.what()).find("hal.comedi.heartbeat: "), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("is also hal.comedi.enable"), std::string::npos)
        << e.what();
  }
  c.heartbeat = ComediChannel{1, 0, 0, 1.0};  // an analog output
  EXPECT_THROW((void)make(c, f), HalError);
}

TEST(ComediRealtime, WithoutAnEnableLineSetEnableDoesNothing) {
  FakeComediDevice f(s626_device_info());
  auto hal = make(rig_config(), f);
  const unsigned lists = f.lists_run();
  EXPECT_EQ(hal->set_enable(true), HalStatus::kOk);
  EXPECT_EQ(f.lists_run(), lists);
}

TEST(ComediRealtime, FailuresReturnAStatusAndKeepTheComediErrorText) {
  FakeComediDevice f(s626_device_info());
  ComediConfig c = rig_config_with_enable(ComediChannel{2, 0, 0, 1.0});
  auto hal = make(c, f);
  HalReading m;
  f.fail_when = [](const Insn& i) -> const char* {
    return i.insn == kInsnRead && i.subdev == 5 ? "Connection timed out" : nullptr;
  };
  EXPECT_EQ(hal->read(m), HalStatus::kReadFailed);
  EXPECT_STREQ(hal->last_error(), "encoder read: Connection timed out");
  f.fail_when = [](const Insn& i) -> const char* {
    return i.insn == kInsnWrite && i.subdev == 1 && (i.chanspec & 0xffff) == 1
               ? "Input/output error"
               : nullptr;
  };
  EXPECT_EQ(hal->write(Eigen::Vector2d(1.0, 1.0)), HalStatus::kWriteFailed);
  EXPECT_STREQ(hal->last_error(), "D/A write: Input/output error");
  EXPECT_EQ(hal->write_zero(), HalStatus::kWriteFailed);
  EXPECT_STREQ(hal->last_error(), "D/A write of 0 V: Input/output error");
  // The first instruction of the list ran before the failing one (as in the kernel): D/A 0 is
  // at 0 V even though the list failed.
  EXPECT_EQ(f.value(1, 0), 0x1fffu);
  f.fail_when = [](const Insn& i) -> const char* {
    return i.subdev == 2 ? "No such device" : nullptr;
  };
  EXPECT_EQ(hal->set_enable(true), HalStatus::kWriteFailed);
  EXPECT_STREQ(hal->last_error(), "amplifier enable (high): No such device");
  f.fail_when = nullptr;
  EXPECT_EQ(hal->read(m), HalStatus::kOk);
}

}  // namespace
}  // namespace armctl::comedi
#endif  // ARMCTL_HAVE_COMEDI
