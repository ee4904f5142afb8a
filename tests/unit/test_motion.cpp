// Start, stop, hold (issue 14): the minimum-jerk approach, the controlled stop by time-scaling,
// Holding, release, and Ready's limits reported without a latch; on the simulated rig at 2000
// counts/rev, judged on the plant's true state (the encoder's 3 mrad count is 0.5 mm at the tip).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "config/feasibility.h"
#include "hal/sim/sim_config.h"
#include "hal/sim/sim_plant.h"
#include "model/min_jerk.h"
#include "runtime/control_core.h"
#include "runtime/motion.h"
#include "support/test_support.h"

namespace armctl {
namespace {

using test::shipped_sim_config;

CartesianReference motion_state(Vec2 y, Vec2 v, Vec2 a) {
  CartesianReference r;
  r.y = y;
  r.ydot = v;
  r.yddot = a;
  return r;
}

TEST(MinJerkMove, MeetsBothEndStatesExactly) {
  const CartesianReference from = motion_state({0.17, 0.01}, {0.0, 0.0}, {0.0, 0.0});
  const CartesianReference to = motion_state({0.10, 0.15}, {0.3, -0.1}, {-1.8, 0.4});
  const MinJerkMove m(from, to, 1.7);
  const CartesianReference a = m.at(0.0), b = m.at(1.7);
  EXPECT_LE((a.y - from.y).norm(), 1e-15);
  EXPECT_LE(a.ydot.norm(), 1e-15);
  EXPECT_LE(a.yddot.norm(), 1e-15);
  EXPECT_LE((b.y - to.y).norm(), 1e-12);
  EXPECT_LE((b.ydot - to.ydot).norm(), 1e-12);
  EXPECT_LE((b.yddot - to.yddot).norm(), 1e-11);
  // The derivatives are those of the position (central differences).
  for (const double t : {0.3, 0.9, 1.4}) {
    const double h = 1e-5;
    const Vec2 v = (m.at(t + h).y - m.at(t - h).y) / (2 * h);
    const Vec2 acc = (m.at(t + h).ydot - m.at(t - h).ydot) / (2 * h);
    EXPECT_LE((v - m.at(t).ydot).norm(), 1e-8) << t;
    EXPECT_LE((acc - m.at(t).yddot).norm(), 1e-7) << t;
  }
}

TEST(MinJerkMove, RestToRestPeaksAreTheClassicProfile) {
  // From rest to rest over T the peak speed is 15/8 D/T at the middle.
  const MinJerkMove m(motion_state({0.0, 0.0}, {}, {}), motion_state({0.1, 0.0}, {}, {}), 2.0);
  EXPECT_NEAR(m.at(1.0).ydot.norm(), 1.875 * 0.1 / 2.0, 1e-12);
}

TEST(MinJerkMove, PlanKeepsWithinTheLimitsAndIsNotMuchLonger) {
  const CartesianReference from = motion_state({0.173, 0.011}, {}, {});
  const CartesianReference to = motion_state({0.106, 0.156}, {0.3, 0.0}, {0.0, -1.8});
  MinJerkMove m;
  ASSERT_TRUE(MinJerkMove::plan(from, to, 0.1, 0.5, 30.0, m));
  const double v_lim = std::max(0.1, 1.05 * 0.3), a_lim = std::max(0.5, 1.05 * 1.8);
  double v_peak = 0.0, a_peak = 0.0;
  for (int i = 0; i <= 2000; ++i) {
    const CartesianReference r = m.at(m.duration_s() * i / 2000.0);
    v_peak = std::max(v_peak, r.ydot.norm());
    a_peak = std::max(a_peak, r.yddot.norm());
  }
  EXPECT_LE(v_peak, v_lim * 1.001);
  EXPECT_LE(a_peak, a_lim * 1.001);
  // The shortest on a 5 % grid: the one before it breaks a limit.
  const MinJerkMove shorter(from, to, m.duration_s() / 1.05);
  double v2 = 0.0, a2 = 0.0;
  for (int i = 0; i <= 128; ++i) {
    const CartesianReference r = shorter.at(shorter.duration_s() * i / 128.0);
    v2 = std::max(v2, r.ydot.norm());
    a2 = std::max(a2, r.yddot.norm());
  }
  EXPECT_TRUE(v2 > v_lim || a2 > a_lim) << "a shorter move was within the limits";
  // No duration up to 0.5 s reaches 16 cm within 0.1 m/s.
  EXPECT_FALSE(MinJerkMove::plan(from, to, 0.1, 0.5, 0.5, m));
}

TEST(MotionSequencer, ControlledStopComesToRestAlongThePathAndHolds) {
  const auto cfg = shipped_sim_config();
  ASSERT_TRUE(cfg);
  const Trajectory traj(cfg->trajectory, cfg->model);
  MotionSequencer seq;
  constexpr double kT = 1e-3;
  seq.begin(0, MinJerkMove{}, 0, 0.5);
  for (std::uint64_t k = 0; k < 1000; ++k) (void)seq.at(k, traj, kT);
  seq.stop(1000, 0.5, kT);
  MotionSample prev = seq.at(1000, traj, kT);
  EXPECT_NEAR(prev.ref.ydot.norm(), 0.3, 1e-9) << "the stop starts at the path's own speed";
  double path_error = 0.0;
  std::uint64_t k = 1001;
  for (; k <= 1500; ++k) {
    const MotionSample m = seq.at(k, traj, kT);
    path_error = std::max(path_error, std::abs(traj.contouring_error(m.ref.y)));
    // The speed falls monotonically (s(sigma) decreasing) and never reverses.
    EXPECT_LE(m.ref.ydot.norm(), prev.ref.ydot.norm() + 1e-12) << k;
    prev = m;
  }
  EXPECT_LE(path_error, 1e-12) << "the stop leaves the circle";
  const MotionSample held = seq.at(1501, traj, kT);
  EXPECT_EQ(held.phase, MotionPhase::kHold);
  EXPECT_EQ(held.ref.ydot.norm(), 0.0);
  // Half the stop's time of path covered: 0.25 s at 0.3 m/s along the circle from t = 1 s.
  EXPECT_LE((held.ref.y - traj.at(1.0 + 0.25).y).norm(), 1e-9);
  EXPECT_EQ(seq.at(9000, traj, kT).ref.y, held.ref.y);
}

// ---- on the simulated rig ------------------------------------------------------------------

struct Bench {
  explicit Bench(Config c)
      : cfg(std::move(c)), hal(sim_plant_params(cfg.plant, cfg.loop.period_s)), core(cfg, hal) {
    core.prime();
  }
  // The plant's true tip position and speed.
  [[nodiscard]] Vec2 tip() { return Kinematics(cfg.model).forward(hal.plant().q()); }
  [[nodiscard]] double tip_speed() {
    const Kinematics kin(cfg.model);
    return (kin.jacobian(hal.plant().q()) * hal.plant().qdot()).norm();
  }
  void tick(TickRecord& rec) { core.tick(k++, rec); }
  Config cfg;
  SimHal hal;
  ControlCore core;
  std::uint64_t k = 0;
};

Config smooth_config() {
  const auto base = shipped_sim_config();
  Config c = *base;
  c.run.approach = ApproachMode::kSmooth;
  c.run.autostart = false;
  return c;
}

TEST(ApproachOnTheRig, ArrivesOnTheTrajectoryWithoutAJumpInU) {
  Bench b(smooth_config());
  TickRecord rec;
  b.tick(rec);
  b.core.command(Command::kStart);
  double step_approach = 0.0, step_lap = 0.0;
  Vec2 last_u(rec.u[0], rec.u[1]);
  bool arrived_checked = false;
  const double lap_s = 2.0 * M_PI * 0.05 / 0.3;
  for (int i = 0; i < 20000; ++i) {
    b.tick(rec);
    ASSERT_EQ(rec.fault, FaultCode::kNone) << i;
    const Vec2 u(rec.u[0], rec.u[1]);
    const double step = (u - last_u).cwiseAbs().maxCoeff();
    last_u = u;
    if (rec.state == LoopState::kApproaching) step_approach = std::max(step_approach, step);
    if (rec.state == LoopState::kRunning) {
      if (!arrived_checked) {
        // The first tick on the trajectory: the tip at its start, moving with it.
        const CartesianReference start = CircleTrajectory(b.cfg.trajectory.circle()).at(0.0);
        EXPECT_LE((b.tip() - start.y).norm(), 1e-3) << "not within 1 mm of the start";
        const Kinematics kin(b.cfg.model);
        const Vec2 v = kin.jacobian(b.hal.plant().q()) * b.hal.plant().qdot();
        EXPECT_LE((v - start.ydot).norm(), 1e-3) << "not within 1 mm/s of the start's velocity";
        arrived_checked = true;
      }
      step_lap = std::max(step_lap, step);
      if (rec.t_s >= lap_s) break;
    }
  }
  ASSERT_TRUE(arrived_checked) << "never left the approach";
  EXPECT_GT(step_approach, 0.0);
  EXPECT_LE(step_approach, step_lap)
      << "the approach's largest tick-to-tick step in u exceeds the lap's";
}

TEST(ControlledStopOnTheRig, RestsWithinStopTimeHoldsThenReleasesToZero) {
  Config c = smooth_config();
  c.run.approach = ApproachMode::kNone;
  Bench b(c);
  TickRecord rec;
  b.tick(rec);
  b.core.command(Command::kStart);
  for (int i = 0; i < 3000; ++i) b.tick(rec);  // 3 s on the circle
  ASSERT_EQ(rec.state, LoopState::kRunning);
  b.core.command(Command::kStop);
  const std::uint64_t stop_k = b.k;
  const auto stop_ticks = static_cast<std::uint64_t>(c.run.stop_time_s / c.loop.period_s);
  while (b.k <= stop_k + stop_ticks) {
    b.tick(rec);
    ASSERT_EQ(rec.fault, FaultCode::kNone);
  }
  EXPECT_EQ(rec.state, LoopState::kHolding);
  EXPECT_LT(b.tip_speed(), 1e-3) << "tip speed above 1 mm/s at the end of stop_time_s";
  const Vec2 stop_point = b.tip();
  double drift = 0.0;
  for (int i = 0; i < 10000; ++i) {  // 10 s of Holding
    b.tick(rec);
    ASSERT_EQ(rec.fault, FaultCode::kNone);
    ASSERT_EQ(rec.state, LoopState::kHolding);
    drift = std::max(drift, (b.tip() - stop_point).norm());
  }
  EXPECT_LE(drift, 0.5e-3) << "Holding let the tip move more than 0.5 mm";
  b.core.command(Command::kRelease);
  for (int i = 0; i < 200 && b.core.state() != LoopState::kReady; ++i) b.tick(rec);
  EXPECT_EQ(b.core.state(), LoopState::kReady);
  b.tick(rec);
  EXPECT_EQ(rec.u[0], 0.0);
  EXPECT_EQ(rec.u[1], 0.0);
}

TEST(ControlledStopOnTheRig, StopReleaseEndsInReadyAndAFiniteRunEndsInHolding) {
  Config c = smooth_config();
  c.run.approach = ApproachMode::kNone;
  c.trajectory.laps = 1;
  Bench b(c);
  TickRecord rec;
  b.tick(rec);
  b.core.command(Command::kStart);
  const double lap_s = 2.0 * M_PI * 0.05 / 0.3;
  const auto end_ticks =
      static_cast<int>((lap_s + c.run.stop_time_s) / c.loop.period_s) + 5;
  for (int i = 0; i < end_ticks; ++i) b.tick(rec);
  EXPECT_EQ(rec.state, LoopState::kHolding) << "one lap, then the controlled stop, then Holding";
  b.core.command(Command::kStart);  // from Holding: a new run approaches from the hold point
  b.tick(rec);
  EXPECT_EQ(rec.state, LoopState::kRunning);
  b.core.command(Command::kStopRelease);
  for (int i = 0; i < 1000 && b.core.state() != LoopState::kReady; ++i) {
    b.tick(rec);
    ASSERT_EQ(rec.fault, FaultCode::kNone);
  }
  EXPECT_EQ(b.core.state(), LoopState::kReady);
}

TEST(ReadyLimits, APostureBeyondALimitIsReportedNotLatchedAndStartIsRefused) {
  Config c = smooth_config();
  c.limits.q_max_deg(1) = 80.0;  // the start posture's q2 = 90 deg is beyond it
  Bench b(c);
  TickRecord rec;
  b.tick(rec);
  EXPECT_EQ(rec.state, LoopState::kReady);
  EXPECT_EQ(rec.fault, FaultCode::kNone);
  EXPECT_EQ(rec.warning, FaultCode::kJointLimit);
  b.core.command(Command::kStart);
  b.tick(rec);
  EXPECT_EQ(rec.state, LoopState::kReady);
  const StartRefusal r = b.core.last_start_refusal();
  EXPECT_EQ(r.count, 1u);
  EXPECT_EQ(r.why, StartRefusal::Why::kPosture);
  EXPECT_NE(describe(r).find("joint limit"), std::string::npos) << describe(r);
  EXPECT_EQ(rec.u[0], 0.0);
}

TEST(ApproachOnTheRig, AnApproachThatWouldSaturateIsRefusedBeforeAnythingMoves) {
  Config c = smooth_config();
  c.approach.max_speed_mps = 2.0;  // a fast, hard move
  c.approach.max_accel_mps2 = 40.0;
  Bench b(c);
  TickRecord rec;
  b.tick(rec);
  b.core.command(Command::kStart);
  b.tick(rec);
  EXPECT_EQ(rec.state, LoopState::kReady);
  const StartRefusal r = b.core.last_start_refusal();
  ASSERT_EQ(r.why, StartRefusal::Why::kApproachLimit) << describe(r);
  EXPECT_NE(describe(r).find("approach: at t = "), std::string::npos) << describe(r);
  EXPECT_EQ(b.hal.plant().applied_u(), Vec2::Zero());
}

}  // namespace
}  // namespace armctl
