// The Comedi backend against its fake device: the s626 counter set-up sequence, one instruction
// list per read and per write without allocation, unwrapping, signs and offsets, the enable
// line, 0 V on every way out, every set-up error message, and a closed loop through a fake
// comedi_test (AI k reads AO k) with the daemon's ControlCore.
#ifdef ARMCTL_HAVE_COMEDI
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>

#include "hal/comedi/comedi_hal.h"
#include "hal/comedi/fake_comedi_device.h"
#include "hal/sim/sim_plant.h"
#include "runtime/control_core.h"
#include "runtime/offline_sim.h"
#include "support/alloc_counter.h"

namespace armctl::comedi {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kCount = 2.0 * M_PI / 2000.0;  // one count at 2000 counts/rev [rad]

// Hands the backend a device it owns while the test keeps the fake to inspect, also after the
// backend is gone.
class Borrowed final : public ComediDevice {
 public:
  explicit Borrowed(FakeComediDevice& f) : f_(f) {}
  std::string driver_name() const override { return f_.driver_name(); }
  std::string board_name() const override { return f_.board_name(); }
  int n_subdevices() const override { return f_.n_subdevices(); }
  SubdeviceType subdevice_type(unsigned s) const override { return f_.subdevice_type(s); }
  int n_channels(unsigned s) const override { return f_.n_channels(s); }
  Sample maxdata(unsigned s, unsigned c) const override { return f_.maxdata(s, c); }
  int n_ranges(unsigned s, unsigned c) const override { return f_.n_ranges(s, c); }
  std::optional<RangeInfo> range(unsigned s, unsigned c, unsigned r) const override {
    return f_.range(s, c, r);
  }
  int do_insnlist(Insn* insns, unsigned n) noexcept override { return f_.do_insnlist(insns, n); }
  const char* error_text() const noexcept override { return f_.error_text(); }

 private:
  FakeComediDevice& f_;
};

// hal.comedi of config/rig.yaml.
ComediConfig rig_config() {
  ComediConfig c;
  c.device = "/dev/comedi0";
  c.board = ComediBoard::kS626;
  c.encoders = {ComediChannel{5, 0, 0, 1.0}, ComediChannel{5, 1, 0, 1.0}};
  c.encoder_counts_per_rev = {2000, 2000};
  c.encoder_q0_deg = {45.0, 90.0};
  c.dacs = {ComediChannel{1, 0, 0, 1.0}, ComediChannel{1, 1, 0, 1.0}};
  return c;
}

// hal.comedi of config/comedi-test.yaml.
ComediConfig comedi_test_config() {
  ComediConfig c;
  c.board = ComediBoard::kGeneric;
  c.encoders = {ComediChannel{0, 2, 0, 1.0}, ComediChannel{0, 3, 0, -1.0}};
  c.encoder_q0_deg = {45.0, 90.0};
  c.dacs = {ComediChannel{1, 0, 0, 1.0}, ComediChannel{1, 1, 0, -1.0}};
  return c;
}

std::unique_ptr<ComediHal> make(const ComediConfig& c, FakeComediDevice& f) {
  return std::make_unique<ComediHal>(c, std::make_unique<Borrowed>(f));
}

// The set-up error for a configuration on a device, or "" if set-up succeeds.
std::string setup_error(const ComediConfig& c, FakeComediDevice& f) {
  try {
    (void)make(c, f);
  } catch (const HalError& e) {
    return e.what();
  }
  return "";
}

std::string setup_error(const ComediConfig& c, DeviceInfo info = s626_device_info()) {
  FakeComediDevice f(std::move(info));
  return setup_error(c, f);
}

// ---- Set-up ----------------------------------------------------------------------------------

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
  ComediConfig c = rig_config();
  c.has_enable = true;
  c.enable = ComediChannel{2, 3, 0, 1.0};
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
  ComediConfig c = rig_config();
  c.has_enable = true;
  c.enable = ComediChannel{2, 5, 0, 1.0};
  auto hal = std::make_unique<ComediHal>(c, std::make_unique<Borrowed>(f), SetupMode::kOutputsOnly);
  for (const LoggedInsn& l : f.log()) EXPECT_NE(l.subdev, 5u) << "touched the counters";
  EXPECT_EQ(f.value(5, 0), 4242u);
  EXPECT_EQ(f.value(1, 0), 0x1fffu);
  EXPECT_EQ(f.value(2, 5), 0u);
  HalReading m;
  EXPECT_EQ(hal->read(m), HalStatus::kReadFailed);
  EXPECT_EQ(hal->write_zero(), HalStatus::kOk);
  EXPECT_EQ(hal->set_enable(false), HalStatus::kOk);
}

// ---- Real-time half --------------------------------------------------------------------------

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
  ComediConfig c = rig_config();
  c.has_enable = true;
  c.enable = ComediChannel{2, 0, 0, 1.0};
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
  ComediConfig c = rig_config();
  c.has_enable = true;
  c.enable = ComediChannel{3, 15, 0, 1.0};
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
  ComediConfig c = rig_config();
  c.has_enable = true;
  c.enable = ComediChannel{3, 15, 0, 1.0};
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
  ComediConfig c = rig_config();
  c.has_enable = true;
  c.enable = ComediChannel{2, 0, 0, 1.0};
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

// ---- 0 V on every way out --------------------------------------------------------------------

TEST(ComediShutdown, DestructorWritesZeroVoltsAndDropsTheEnable) {
  FakeComediDevice f(s626_device_info());
  ComediConfig c = rig_config();
  c.has_enable = true;
  c.enable = ComediChannel{4, 7, 0, 1.0};
  {
    auto hal = make(c, f);
    ASSERT_EQ(hal->set_enable(true), HalStatus::kOk);
    ASSERT_EQ(hal->write(Eigen::Vector2d(7.5, -6.0)), HalStatus::kOk);
    EXPECT_NE(f.value(1, 0), 0x1fffu);
    EXPECT_EQ(f.value(4, 7), 1u);
  }
  EXPECT_EQ(f.value(1, 0), 0x1fffu);
  EXPECT_EQ(f.value(1, 1), 0x1fffu);
  EXPECT_EQ(f.value(4, 7), 0u);
}

TEST(ComediShutdown, CloseWritesZeroVoltsAndCanBeRepeated) {
  FakeComediDevice f(comedi_test_device_info());
  auto hal = make(comedi_test_config(), f);
  ASSERT_EQ(hal->write(Eigen::Vector2d(-4.0, 4.0)), HalStatus::kOk);
  hal->close();
  EXPECT_EQ(f.value(1, 0), 32768u);
  EXPECT_EQ(f.value(1, 1), 32768u);
  hal->close();
  EXPECT_EQ(f.value(1, 0), 32768u);
}

// ---- Set-up errors: one clear line each ------------------------------------------------------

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
  ComediConfig c = rig_config();
  c.has_enable = true;
  c.enable = ComediChannel{2, 1, 0, 1.0};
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

// ---- Closed loop through a fake comedi_test --------------------------------------------------

// The QEMU test's arrangement in-process: the daemon's ControlCore drives the backend on a
// fake comedi_test whose AI channel k reads AO channel k; between ticks the test plays
// armctl-plant-emulator (reads the D/A codes, steps SimPlant, writes counts to AO 2/3 near the
// 16-bit wrap). The contour must match the simulated backend's.
TEST(ComediClosedLoop, TracksTheCircleLikeTheSimulatedBackend) {
  const ConfigResult r = load_config(std::string(ARMCTL_SOURCE_DIR) + "/config/comedi-test.yaml");
  ASSERT_TRUE(r.config) << (r.errors.empty() ? "" : r.errors.front());
  const Config& cfg = *r.config;
  ASSERT_EQ(cfg.hal.backend, HalBackend::kComedi);

  FakeComediDevice f(comedi_test_device_info());
  f.set_loopback(0, 1);
  SimPlant plant(sim_plant_params(cfg.plant, cfg.loop.period_s));
  const std::array<std::int64_t, 2> base{65530, 3};  // both joints cross the wrap
  int wraps = 0;
  std::array<Sample, 2> last{};
  const auto write_counts = [&](ComediHal* hal) {
    for (std::size_t i = 0; i < 2; ++i) {
      const EncoderScale& e = hal ? hal->plan().encoders[i].scale
                                  : EncoderScale{cfg.hal.comedi.encoder_q0_deg[i] * kDeg,
                                                 cfg.hal.comedi.encoders[i].sign, 2000};
      const double c =
          std::floor((plant.q()(static_cast<Eigen::Index>(i)) - e.q0_rad) / kCount * e.sign + 0.5);
      const auto code =
          static_cast<Sample>(((base[i] + static_cast<std::int64_t>(c)) % 65536 + 65536) % 65536);
      if (hal && std::abs(static_cast<double>(code) - last[i]) > 32768) ++wraps;
      last[i] = code;
      f.set_value(1, cfg.hal.comedi.encoders[i].channel, code);
    }
  };
  write_counts(nullptr);
  ComediHal hal(cfg.hal.comedi, std::make_unique<Borrowed>(f));
  ControlCore core(cfg, hal);
  core.prime();
  core.command(Command::kStart);

  const double settle_s = 2.0;
  double ec_min = 1e9, ec_max = -1e9;
  const auto n = static_cast<std::uint64_t>(6.0 / cfg.loop.period_s);
  for (std::uint64_t k = 0; k < n; ++k) {
    if (k > 0) {
      Eigen::Vector2d u;
      for (std::size_t i = 0; i < 2; ++i) {
        const DacPlan& d = hal.plan().dacs[i];
        u(static_cast<Eigen::Index>(i)) =
            cfg.hal.comedi.dacs[i].sign * d.codec.decode(f.value(1, d.channel));
      }
      plant.step(u);
      write_counts(&hal);
    }
    TickRecord rec;
    core.tick(k, rec);
    ASSERT_NE(rec.state, LoopState::kFault) << "tick " << k << ": " << to_string(rec.fault);
    if (rec.state == LoopState::kRunning && rec.t_s >= settle_s) {
      ec_min = std::min(ec_min, rec.ec_m);
      ec_max = std::max(ec_max, rec.ec_m);
    }
  }
  EXPECT_GT(wraps, 0) << "the encoder codes never crossed the 16-bit wrap";
  SimulationOptions opt;
  opt.duration_s = 6.0;
  opt.settle_s = settle_s;
  const SimulationResult sim = run_offline(cfg, opt);
  const double pp = ec_max - ec_min;
  RecordProperty("comedi_contour_pp_m", std::to_string(pp));
  RecordProperty("sim_contour_pp_m", std::to_string(sim.contour_pp_m));
  RecordProperty("wraps", wraps);
  EXPECT_GT(pp, 0.0);
  EXPECT_NEAR(pp, sim.contour_pp_m, 0.1 * sim.contour_pp_m + 1e-4)
      << "comedi p-p " << pp << " m, sim p-p " << sim.contour_pp_m << " m";
  core.zero_outputs();
  EXPECT_EQ(f.value(1, 0), 32768u);
  EXPECT_EQ(f.value(1, 1), 32768u);
}

}  // namespace
}  // namespace armctl::comedi
#endif  // ARMCTL_HAVE_COMEDI
