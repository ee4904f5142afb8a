// Start, stop, hold: the minimum-jerk approach, the controlled stop by time-scaling,
// Holding, release, and Ready's limits reported without a latch; on the simulated rig at 2000
// counts/rev, judged on the plant's true state (the encoder's 3 mrad count is 0.5 mm at the tip).
// The true tip velocity carries a ripple from the quantised measurement (on the shipped circle
// 4.2 mm/s rms, 11 mm/s peak, against the reference, measured at 2000 counts/rev): velocities
// are judged averaged over 20 ms (arrival) and 50 ms (rest), which that ripple does not reach.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "config/config.h"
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

CartesianReference motion_state(const Vec2& y, const Vec2& v, const Vec2& a) {
  return CartesianReference{y, v, a};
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
  const Vec2 zero = Vec2::Zero();
  const MinJerkMove m(motion_state({0.0, 0.0}, zero, zero), motion_state({0.1, 0.0}, zero, zero),
                      2.0);
  EXPECT_NEAR(m.at(1.0).ydot.norm(), 1.875 * 0.1 / 2.0, 1e-12);
}

TEST(MinJerkMove, PlanKeepsWithinTheLimitsAndIsNotMuchLonger) {
  const CartesianReference from = motion_state({0.173, 0.011}, Vec2::Zero(), Vec2::Zero());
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

TEST(MinJerkMove, AStartAtRestWithAnAccelerationIsApproachedAtRest) {
  // A clamped spline starts at rest with an acceleration: arriving with it would add a speed
  // that grows with the duration (no duration keeps 0.1 m/s), so the move arrives at rest.
  const CartesianReference from = motion_state({0.173, 0.011}, Vec2::Zero(), Vec2::Zero());
  const CartesianReference to = motion_state({0.12, 0.14}, Vec2::Zero(), {0.1528, -0.5642});
  MinJerkMove m;
  ASSERT_TRUE(MinJerkMove::plan(from, to, 0.1, 0.5, 30.0, m));
  const CartesianReference end = m.at(m.duration_s());
  EXPECT_LE((end.y - to.y).norm(), 1e-12);
  EXPECT_LE(end.ydot.norm(), 1e-12);
  EXPECT_LE(end.yddot.norm(), 1e-9);
  for (int i = 0; i <= 512; ++i) {
    EXPECT_LE(m.at(m.duration_s() * i / 512.0).ydot.norm(), 0.1 * 1.001) << i;
  }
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
  std::vector<Vec2> tips;  // the true tip, every tick
  std::size_t arrival = 0;
  const double lap_s = 2.0 * M_PI * 0.05 / 0.3;
  for (int i = 0; i < 20000; ++i) {
    b.tick(rec);
    ASSERT_EQ(rec.fault, FaultCode::kNone) << i;
    tips.push_back(b.tip());
    const Vec2 u(rec.u[0], rec.u[1]);
    const double step = (u - last_u).cwiseAbs().maxCoeff();
    last_u = u;
    if (rec.state == LoopState::kApproaching) step_approach = std::max(step_approach, step);
    if (rec.state == LoopState::kRunning) {
      if (arrival == 0) {
        arrival = tips.size() - 1;
        // The first tick on the trajectory: the tip at its start.
        const CartesianReference start = CircleTrajectory(b.cfg.trajectory.circle()).at(0.0);
        EXPECT_LE((b.tip() - start.y).norm(), 1e-3) << "not within 1 mm of the start";
      }
      step_lap = std::max(step_lap, step);
      if (rec.t_s >= lap_s) break;
    }
  }
  ASSERT_GT(arrival, 10u) << "never left the approach";
  // Moving with the reference: the tip's velocity over the 20 ms around the arrival against
  // the reference's over the same ticks (the approach's last 10 ms, the circle's first 10 ms).
  const double period = b.cfg.loop.period_s;
  const Vec2 tip_v = (tips[arrival + 10] - tips[arrival - 10]) / (20 * period);
  const CircleTrajectory circle(b.cfg.trajectory.circle());
  // The approach arrives with the circle's velocity and acceleration: over its last 10 ms it is
  // the circle continued backwards to second order (a few nm here).
  const Vec2 ref_v = (circle.at(10 * period).y - circle.at(0.0).y) / (20 * period) +
                     (circle.at(0.0).y - circle.at(-10 * period).y) / (20 * period);
  const double arrival_error = (tip_v - ref_v).norm();
  // The controller's own velocity error on the lap that follows, the same 20 ms means: the
  // approach must leave the arm moving no worse than tracking does (at 0.3 m/s the
  // synthetic-velocity loop lags by 1-2 mm/s; a bound of 1 mm/s is below what this
  // controller holds on the circle at 2000 counts/rev).
  double lap_error = 0.0;
  for (std::size_t i = arrival + 20; i + 10 < tips.size(); i += 10) {
    const double t = static_cast<double>(i - arrival) * period;
    const Vec2 v = (tips[i + 10] - tips[i - 10]) / (20 * period);
    const Vec2 r = (circle.at(t + 10 * period).y - circle.at(t - 10 * period).y) / (20 * period);
    lap_error = std::max(lap_error, (v - r).norm());
  }
  std::printf(
      "arrival: tip %.3f mm from the start, velocity error %.2f mm/s (20 ms mean); the "
      "lap's largest %.2f mm/s; largest u step approach %.4f V, lap %.4f V\n",
      (tips[arrival] - circle.at(0.0).y).norm() * 1e3, arrival_error * 1e3, lap_error * 1e3,
      step_approach, step_lap);
  EXPECT_LE(arrival_error, std::max(1e-3, lap_error))
      << "the arrival's velocity error exceeds both 1 mm/s and the lap's own";
  EXPECT_GT(step_approach, 0.0);
  EXPECT_LE(step_approach, step_lap)
      << "the approach's largest tick-to-tick step in u exceeds the lap's";
}

// A trajectory that starts at rest (config/trajectories/waypoints.yaml): there the tip arrives
// within the 1 mm and 1 mm/s (50 ms mean), which a moving start cannot give (above).
TEST(ApproachOnTheRig, ArrivesAtAStartAtRestWithin1mmAnd1mmPerSecond) {
  const std::string sim = test::source_path("config/sim.yaml");
  const std::string file = test::source_path("config/trajectories/waypoints.yaml");
  std::string error;
  const std::optional<TrajectoryOverride> t = read_trajectory_override(file, error);
  ASSERT_TRUE(t) << error;
  const ConfigResult r = load_config(sim, {}, &*t);
  ASSERT_TRUE(r.config) << test::joined(r.errors);
  Config c = *r.config;
  c.run.approach = ApproachMode::kSmooth;
  c.run.autostart = false;
  Bench b(c);
  const Trajectory traj(c.trajectory, c.model);
  TickRecord rec;
  b.tick(rec);
  b.core.command(Command::kStart);
  std::vector<Vec2> tips;
  std::size_t arrival = 0;
  for (int i = 0; i < 40000 && (arrival == 0 || tips.size() < arrival + 30); ++i) {
    b.tick(rec);
    ASSERT_EQ(rec.fault, FaultCode::kNone) << i;
    tips.push_back(b.tip());
    if (rec.state == LoopState::kRunning && arrival == 0) arrival = tips.size() - 1;
  }
  ASSERT_GT(arrival, 25u) << "never left the approach";
  const double period = c.loop.period_s;
  const double position_error = (tips[arrival] - traj.at(0.0).y).norm();
  // The start is at rest: the tip's mean velocity over the 50 ms around the arrival.
  const double speed = (tips[arrival + 25] - tips[arrival - 25]).norm() / (50 * period);
  std::printf("arrival at a start at rest: %.3f mm from it, %.3f mm/s (50 ms mean)\n",
              position_error * 1e3, speed * 1e3);
  EXPECT_LE(position_error, 1e-3);
  EXPECT_LE(speed, 1e-3);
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
  const Vec2 stop_point = b.tip();
  for (int i = 0; i < 50; ++i) b.tick(rec);
  EXPECT_LT((b.tip() - stop_point).norm() / 0.05, 1e-3)
      << "tip speed above 1 mm/s (50 ms mean) at the end of stop_time_s";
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
  const auto end_ticks = static_cast<int>((lap_s + c.run.stop_time_s) / c.loop.period_s) + 5;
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

// approach none from a rest posture off the trajectory's start would step the reference: refused
// over run.max_start_offset_m, naming the distance and run.approach: smooth; within it, Running.
TEST(ApproachOnTheRig, AStartWithoutApproachFarFromTheTrajectoryIsRefused) {
  Config c = smooth_config();
  c.run.approach = ApproachMode::kNone;
  c.run.max_start_offset_m = 0.005;  // the schema's default
  Bench b(c);
  TickRecord rec;
  b.tick(rec);
  const double offset = (b.tip() - b.core.trajectory().at(0.0).y).norm();
  ASSERT_GT(offset, 0.15) << "q(0) is 160 mm from the circle's start";
  b.core.command(Command::kStart);
  b.tick(rec);
  EXPECT_EQ(rec.state, LoopState::kReady);
  const StartRefusal r = b.core.last_start_refusal();
  ASSERT_EQ(r.why, StartRefusal::Why::kStartOffset) << describe(r);
  char want[96];
  std::snprintf(want, sizeof want, "the tip is %.1f mm from the trajectory's start", offset * 1e3);
  EXPECT_NE(describe(r).find(want), std::string::npos) << describe(r);
  EXPECT_NE(describe(r).find("run.max_start_offset_m = 5.0 mm"), std::string::npos) << describe(r);
  EXPECT_NE(describe(r).find("run.approach: smooth"), std::string::npos) << describe(r);
  EXPECT_EQ(b.hal.plant().applied_u(), Vec2::Zero());
  // Allowed that far, it runs from the first tick.
  c.run.max_start_offset_m = offset + 1e-3;
  Bench far(c);
  far.tick(rec);
  far.core.command(Command::kStart);
  far.tick(rec);
  EXPECT_EQ(rec.state, LoopState::kRunning);
}

}  // namespace
}  // namespace armctl
