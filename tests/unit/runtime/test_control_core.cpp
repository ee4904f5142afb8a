// The control core with a fake HAL that fails on the Nth read or write: faults, checks on the
// measurement, the release ramp, and a tick that never allocates.
#include <gtest/gtest.h>

#include <vector>

#include "runtime/control_core.h"
#include "support/alloc_counter.h"
#include "support/fake_hal.h"
#include "support/test_support.h"

namespace armctl {
namespace {

using test::shipped_sim_config;

// A core on its own copy of a configuration and a FakeHal (scripted by the test), with start
// given before the first tick.
struct FakeRig {
  explicit FakeRig(const Config& c) : cfg(c), core(cfg, hal) { core.command(Command::kStart); }
  Config cfg;
  test::FakeHal hal;
  ControlCore core;
  TickRecord rec;
};

TEST(ControlCore, ReadFailureFaultsAndWritesZeroInTheSameTick) {
  FakeRig r(*shipped_sim_config());
  r.hal.fail_read_at = 4;
  for (std::uint64_t k = 0; k < 3; ++k) {
    r.core.tick(k, r.rec);
    ASSERT_EQ(r.rec.state, LoopState::kRunning);
  }
  EXPECT_NE(r.hal.last_u.norm(), 0.0) << "running: the controller commands a voltage";
  const int zeros_before = r.hal.zero_writes;
  r.core.tick(3, r.rec);  // the 4th read fails
  EXPECT_EQ(r.rec.state, LoopState::kFault);
  EXPECT_EQ(r.rec.fault, FaultCode::kHalRead);
  EXPECT_EQ(r.core.fault(), FaultCode::kHalRead);
  EXPECT_EQ(r.hal.zero_writes, zeros_before + 1) << "0 V must be written in the failing tick";
  EXPECT_EQ(r.hal.last_u.norm(), 0.0);
  EXPECT_STREQ(to_string(r.core.fault()), "HAL read failed");
  // Latched: more ticks and a start request do not leave Fault; outputs stay at 0 V.
  r.core.command(Command::kStart);
  for (std::uint64_t k = 4; k < 10; ++k) r.core.tick(k, r.rec);
  EXPECT_EQ(r.core.state(), LoopState::kFault);
  EXPECT_EQ(r.hal.last_u.norm(), 0.0);
  // Only clear-fault leaves it, to Ready (never straight back to motion).
  r.core.command(Command::kClearFault);
  r.core.tick(10, r.rec);
  EXPECT_EQ(r.core.state(), LoopState::kReady);
  r.core.tick(11, r.rec);
  EXPECT_EQ(r.rec.state, LoopState::kReady);
  EXPECT_EQ(r.hal.last_u.norm(), 0.0);
}

TEST(ControlCore, WriteFailureFaultsAndWritesZero) {
  FakeRig r(*shipped_sim_config());
  r.hal.fail_write_at = 3;
  r.core.tick(0, r.rec);
  r.core.tick(1, r.rec);
  ASSERT_EQ(r.rec.state, LoopState::kRunning);
  const int zeros_before = r.hal.zero_writes;
  r.core.tick(2, r.rec);
  EXPECT_EQ(r.rec.state, LoopState::kFault);
  EXPECT_EQ(r.rec.fault, FaultCode::kHalWrite);
  EXPECT_EQ(r.hal.zero_writes, zeros_before + 1);
  EXPECT_EQ(r.rec.u[0], 0.0);
  EXPECT_EQ(r.rec.u[1], 0.0);
}

TEST(ControlCore, EncoderJumpIsAFault) {
  FakeRig r(*shipped_sim_config());
  r.core.tick(0, r.rec);
  r.core.tick(1, r.rec);
  r.hal.q(0) += 0.2;  // 0.2 rad in 1 ms = 200 rad/s, beyond max_joint_speed_rad_s = 30
  r.core.tick(2, r.rec);
  EXPECT_EQ(r.rec.fault, FaultCode::kEncoderJump);
  EXPECT_EQ(r.hal.last_u.norm(), 0.0);
}

TEST(ControlCore, SkippedPeriodsWidenTheJumpAllowance) {
  FakeRig r(*shipped_sim_config());
  r.core.tick(0, r.rec);
  r.hal.q(0) += 0.1;  // 0.1 rad over 10 periods = 10 rad/s: physically possible
  r.core.tick(10, r.rec);
  EXPECT_EQ(r.rec.state, LoopState::kRunning) << to_string(r.rec.fault);
}

// In Ready nothing is driven: a posture beyond the limits is a warning, not a latched fault (a
// fault would re-latch at once after clear-fault). Driven, the same posture faults.
TEST(ControlCore, WorkspaceAndSingularityWarnInReadyAndFaultWhenDriven) {
  const auto cfg = shipped_sim_config();
  {
    test::FakeHal hal;
    hal.q << M_PI / 4, 0.02;  // nearly stretched: r close to l1 + l2 and det J near 0
    ControlCore core(*cfg, hal);
    TickRecord rec;
    core.tick(0, rec);
    EXPECT_EQ(rec.state, LoopState::kReady);
    EXPECT_EQ(rec.fault, FaultCode::kNone);
    EXPECT_TRUE(rec.warning == FaultCode::kWorkspace || rec.warning == FaultCode::kSingular ||
                rec.warning == FaultCode::kJointLimit);
    core.command(Command::kStart);
    core.tick(1, rec);
    EXPECT_EQ(rec.state, LoopState::kReady) << "start accepted from beyond a limit";
    EXPECT_EQ(hal.last_u.norm(), 0.0);
  }
  {
    Config c = *cfg;
    c.limits.workspace_r_max_m = 0.5;  // let the singular-posture check be the one that trips
    c.limits.q_min_deg(1) = -10;
    FakeRig r(c);
    r.hal.q << M_PI / 4, M_PI / 2;
    r.core.tick(0, r.rec);
    ASSERT_EQ(r.rec.state, LoopState::kRunning);
    // Towards the stretched posture at 20 rad/s (within the encoder-jump bound).
    std::uint64_t k = 1;
    for (; k < 200 && r.rec.state != LoopState::kFault; ++k) {
      r.hal.q(1) = std::max(0.05, r.hal.q(1) - 0.02);
      r.core.tick(k, r.rec);
    }
    EXPECT_EQ(r.rec.fault, FaultCode::kSingular);
  }
}

TEST(ControlCore, VoltagePolicyFaultRefusesWhatSaturateClips) {
  Config c = *shipped_sim_config();
  c.limits.u_max_V << 0.1, 0.1;  // the start transient needs more than this
  FakeRig clip(c);
  clip.core.tick(0, clip.rec);
  EXPECT_EQ(clip.rec.state, LoopState::kRunning);
  EXPECT_LE(std::abs(clip.rec.u[0]), 0.1);
  EXPECT_LE(std::abs(clip.rec.u[1]), 0.1);
  EXPECT_NEAR(std::max(std::abs(clip.rec.u[0]), std::abs(clip.rec.u[1])), 0.1, 1e-12);

  c.limits.u_policy = VoltagePolicy::kFault;
  FakeRig strict(c);
  strict.core.tick(0, strict.rec);
  EXPECT_EQ(strict.rec.fault, FaultCode::kVoltageLimit);
  EXPECT_EQ(strict.hal.last_u.norm(), 0.0);
}

TEST(ControlCore, ReadyWritesZeroAndDoesNotMoveUntilStarted) {
  const auto cfg = shipped_sim_config();
  test::FakeHal hal;
  ControlCore core(*cfg, hal);
  TickRecord rec;
  for (std::uint64_t k = 0; k < 20; ++k) {
    core.tick(k, rec);
    EXPECT_EQ(rec.state, LoopState::kReady);
  }
  EXPECT_EQ(hal.writes, 0);
  EXPECT_EQ(hal.zero_writes, 20);
}

TEST(ControlCore, ReleaseRampsLinearlyToZeroThenReady) {
  Config c = *shipped_sim_config();
  c.run.stop_ramp_s = 0.010;         // 10 ticks
  c.run.stop_time_s = 0.010;         // the controlled stop before it: 10 ticks
  c.limits.encoder_frozen_s = 60.0;  // the fake's encoders never move
  FakeRig r(c);
  std::uint64_t k = 0;
  for (; k < 5; ++k) r.core.tick(k, r.rec);
  r.core.command(Command::kStop);
  for (; k < 40 && r.core.state() != LoopState::kHolding; ++k) r.core.tick(k, r.rec);
  ASSERT_EQ(r.core.state(), LoopState::kHolding);
  r.core.tick(k++, r.rec);
  const Pair u_last = r.rec.u;
  ASSERT_GT(std::abs(u_last[0]) + std::abs(u_last[1]), 0.0);
  r.core.command(Command::kRelease);
  std::vector<double> ramp;
  for (const std::uint64_t end = k + 40; k < end && r.core.state() != LoopState::kReady; ++k) {
    r.core.tick(k, r.rec);
    if (r.rec.state == LoopState::kReleasing) ramp.push_back(r.rec.u[0]);
  }
  EXPECT_EQ(r.core.state(), LoopState::kReady);
  ASSERT_EQ(ramp.size(), 10u);
  for (std::size_t i = 0; i < ramp.size(); ++i) {
    EXPECT_NEAR(ramp[i], u_last[0] * (1.0 - static_cast<double>(i) / 10.0), 1e-12);
  }
  EXPECT_EQ(r.rec.u[0], 0.0);
  EXPECT_EQ(r.hal.last_u.norm(), 0.0);
}

// A reload while Releasing: a longer ramp continues from the output as it is (never a step
// up), and a lower u_max_V holds from the very tick it is applied.
TEST(ControlCore, AReloadWhileReleasingNeverStepsTheOutputUp) {
  Config c = *shipped_sim_config();
  c.run.stop_ramp_s = 0.5;
  c.limits.encoder_frozen_s = 60.0;  // the fake's encoders never move
  FakeRig r(c);
  std::uint64_t k = 0;
  for (; k < 50; ++k) r.core.tick(k, r.rec);
  r.core.command(Command::kStopRelease);
  while (k < 5000 && r.rec.state != LoopState::kReleasing) r.core.tick(k++, r.rec);
  for (int i = 0; i < 200; ++i) r.core.tick(k++, r.rec);  // 40 % down the 0.5 s ramp
  ASSERT_EQ(r.rec.state, LoopState::kReleasing);
  const double before = std::abs(r.rec.u[0]) + std::abs(r.rec.u[1]);
  ASSERT_GT(before, 0.0);
  Config longer = c;
  longer.run.stop_ramp_s = 5.0;
  ASSERT_TRUE(r.core.offer_config(&longer));
  r.core.tick(k++, r.rec);
  EXPECT_TRUE(r.rec.config_applied);
  const double after = std::abs(r.rec.u[0]) + std::abs(r.rec.u[1]);
  EXPECT_LE(after, before + 1e-12) << "the output stepped up when the ramp got longer";
  EXPECT_GT(after, 0.9 * before) << "the ramp restarted from its first command";
  (void)r.core.take_retired();
  Config lower = longer;
  lower.limits.u_max_V = {0.01, 0.01};
  ASSERT_TRUE(r.core.offer_config(&lower));
  r.core.tick(k++, r.rec);
  EXPECT_TRUE(r.rec.config_applied);
  EXPECT_LE(std::abs(r.rec.u[0]), 0.01) << "a lower u_max_V did not hold in the tick it came";
  EXPECT_LE(std::abs(r.rec.u[1]), 0.01);
  (void)r.core.take_retired();
}

TEST(ControlCore, TickDoesNotAllocateInAnyState) {
  ARMCTL_SKIP_IF_ALLOCATIONS_UNCOUNTED();
  Config c = *shipped_sim_config();
  c.run.approach = ApproachMode::kSmooth;  // the approach is planned and checked in the tick
  c.run.stop_time_s = 0.05;
  c.limits.encoder_frozen_s = 60.0;  // the fake's encoders never move
  test::FakeHal hal;
  hal.fail_read_at = 1600;
  ControlCore core(c, hal);
  TickRecord rec;
  core.tick(0, rec);  // warm-up
  std::vector<LoopState> seen;
  seen.reserve(8);
  const std::size_t before = test::allocations_on_this_thread();
  core.command(Command::kStart);
  const auto run = [&](std::uint64_t from, std::uint64_t to) {
    for (std::uint64_t k = from; k < to; ++k) {
      core.tick(k, rec);
      if (seen.size() < 8 && (seen.empty() || seen.back() != rec.state)) seen.push_back(rec.state);
    }
  };
  run(1, 800);  // Approaching (the fake's tip is 16 cm from the circle's start)
  core.command(Command::kStop);
  run(800, 1000);  // Stopping, Holding
  core.command(Command::kRelease);
  run(1000, 1700);  // Releasing, Ready, then Fault (the read failure)
  core.command(Command::kClearFault);
  core.tick(1700, rec);
  EXPECT_EQ(test::allocations_on_this_thread(), before);
  EXPECT_EQ(seen, (std::vector<LoopState>{LoopState::kApproaching, LoopState::kStopping,
                                          LoopState::kHolding, LoopState::kReleasing,
                                          LoopState::kReady, LoopState::kFault}));
}

}  // namespace
}  // namespace armctl
