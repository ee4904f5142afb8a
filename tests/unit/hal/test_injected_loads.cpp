// The loads plant.faults puts on the simulated arm itself: an external torque (a push, a
// collision), a payload (the plant's theta changes) and an amplifier loss (a joint's drive
// scaled), on the SimHal alone: each acts from exactly its tick, by exactly what the model says.
// Their effect on the control loop is in test_fault_injection.cpp.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <functional>
#include <vector>

#include "hal/sim/sim_config.h"
#include "hal/sim/sim_plant.h"
#include "model/dynamics.h"

namespace armctl {
namespace {

using Eigen::Vector2d;

// The exact state after each tick's on_tick.
struct PlantTrack {
  std::vector<Vector2d> q, qdot;
};

// Ticks 0..n of a SimHal enabled at tick 0 and commanded u every tick; `each` (if given) runs
// after the tick's on_tick and may change the plant or the command.
PlantTrack drive_plant(SimHal& hal, Vector2d u, std::uint64_t n,
                       const std::function<void(std::uint64_t, SimHal&, Vector2d&)>& each = {}) {
  PlantTrack t;
  HalReading r;
  for (std::uint64_t k = 0; k <= n; ++k) {
    hal.on_tick(k);
    if (k == 0) EXPECT_EQ(hal.set_enable(true), HalStatus::kOk);
    if (each) each(k, hal, u);
    EXPECT_EQ(hal.read(r), HalStatus::kOk);
    t.q.push_back(r.exact_q);
    t.qdot.push_back(r.exact_qdot);
    EXPECT_EQ(hal.write(u), HalStatus::kOk);
  }
  return t;
}

// A load of this kind on joint (0-based), due 100 periods after the enable.
SimFault load_at_100(SimFaultKind kind, int joint) {
  SimFault f;
  f.kind = kind;
  f.at_periods = 100;
  f.joint = joint;
  return f;
}

// p (default: the plain plant) with f its only fault.
SimPlantParams params_with(const SimFault& f, SimPlantParams p = {}) {
  p.faults[0] = f;
  p.fault_count = 1;
  return p;
}

const Vector2d kDriveV{1.0, 0.5};

TEST(InjectedLoads, ExternalTorqueActsFromItsTickForExactlyItsDuration) {
  SimFault push = load_at_100(SimFaultKind::kExternalTorque, 0);
  push.duration_periods = 50;
  push.torque_V = 2.0;
  SimHal pushed(params_with(push));
  SimHal plain{SimPlantParams{}};
  std::vector<double> seen(301, 0.0);
  const PlantTrack a = drive_plant(pushed, kDriveV, 300, [&seen](auto k, SimHal& h, Vector2d&) {
    // The torque of the period that ended at this tick.
    if (k > 0) seen[k - 1] = h.plant().external_torque()(0);
  });
  const PlantTrack b = drive_plant(plain, kDriveV, 300);
  for (std::uint64_t k = 0; k < 300; ++k) {
    EXPECT_EQ(seen[k], k >= 100 && k < 150 ? 2.0 : 0.0) << "period " << k;
  }
  EXPECT_EQ(a.q[100], b.q[100]) << "the push acts from tick 100 on";
  EXPECT_NE(a.q[101], b.q[101]);
  // Exactly the plant pushed by hand over the periods 100..149.
  SimHal by_hand{SimPlantParams{}};
  const PlantTrack c = drive_plant(by_hand, kDriveV, 300, [](auto k, SimHal& h, Vector2d&) {
    if (k == 100) h.plant().set_external_torque({2.0, 0.0});
    if (k == 150) h.plant().set_external_torque({0.0, 0.0});
  });
  EXPECT_EQ(a.q, c.q);
  EXPECT_EQ(a.qdot, c.qdot);
  // The first pushed period starts from the same state in both: its velocity change differs by
  // the model's M-bar(q)^-1 tau T, to within the states' drift over one period.
  const Dynamics dyn(kPaperTheta);
  const SimPlantParams defaults;
  const double period_s = defaults.period_s;
  const Vector2d predicted = dyn.inertia(a.q[100]).inverse() * Vector2d(2.0 * period_s, 0.0);
  const Vector2d got = a.qdot[101] - b.qdot[101];
  EXPECT_NEAR(got(0), predicted(0), 0.01 * std::abs(predicted(0)));
  EXPECT_NEAR(got(1), predicted(1), 0.01 * std::abs(predicted(1)));
}

TEST(InjectedLoads, APushAddsAfterTheDASaturation) {
  // 50 V saturates at 10 V; the push adds 2 V to that: the arm gets 12 V, as a plant with a
  // 20 V D/A given 12 V does.
  SimPlant pushed{SimPlantParams{}};
  pushed.set_external_torque({2.0, 0.0});
  pushed.step({50.0, 0.0});
  SimPlantParams wide;
  wide.u_limit_V = 20.0;
  SimPlant twelve(wide);
  twelve.step({12.0, 0.0});
  EXPECT_EQ(pushed.qdot(), twelve.qdot());
  EXPECT_EQ(pushed.applied_u(), Vector2d(10.0, 0.0)) << "applied_u is the D/A's output";
}

TEST(InjectedLoads, AmplifierLossScalesTheDriveFromItsTickUntilDisabled) {
  SimFault loss = load_at_100(SimFaultKind::kAmplifierLoss, 1);
  loss.gain = 0.5;
  SimHal lossy(params_with(loss));
  std::vector<double> gain(301, 0.0);
  const PlantTrack a = drive_plant(lossy, kDriveV, 300, [&gain](auto k, SimHal& h, Vector2d&) {
    if (k > 0) gain[k - 1] = h.plant().drive_gain()(1);
  });
  for (std::uint64_t k = 0; k < 300; ++k) EXPECT_EQ(gain[k], k >= 100 ? 0.5 : 1.0) << k;
  // The same as a full amplifier given half the command on joint 2 from tick 100 on.
  SimHal halved{SimPlantParams{}};
  const PlantTrack b = drive_plant(halved, kDriveV, 300, [](auto k, SimHal&, Vector2d& u) {
    if (k == 100) u(1) *= 0.5;
  });
  EXPECT_EQ(a.q, b.q);
  EXPECT_EQ(a.qdot, b.qdot);
  SimHal plain{SimPlantParams{}};
  const PlantTrack c = drive_plant(plain, kDriveV, 300);
  EXPECT_EQ(a.q[100], c.q[100]);
  EXPECT_NE(a.q[101](1), c.q[101](1));
  // Disabling the amplifier ends the loss; the next start re-arms it at_s later.
  ASSERT_EQ(lossy.set_enable(false), HalStatus::kOk);
  EXPECT_EQ(lossy.plant().drive_gain(), Vector2d::Ones());
  ASSERT_EQ(lossy.set_enable(true), HalStatus::kOk);
  lossy.on_tick(400);
  EXPECT_EQ(lossy.plant().drive_gain(), Vector2d::Ones());
  lossy.on_tick(402);
  EXPECT_EQ(lossy.plant().drive_gain()(1), 0.5) << "re-armed at the enable (period 300) + 100";
}

// Table 1 with a mass on link 2: the inertial parameters theta_1..6 larger, friction the same.
constexpr ThetaVector kLoadedTheta = {0.0720, 0.0060, 0.0055, 0.0240, 0.0350, 0.0260,
                                      0.0070, 0.0071, 0.0571, 0.0067, 0.0554, 0.0105};

TEST(InjectedLoads, PayloadChangesTheDynamicsFromItsTick) {
  SimFault payload = load_at_100(SimFaultKind::kPayload, 1);
  payload.theta = kLoadedTheta;
  SimHal loaded(params_with(payload));
  const PlantTrack a = drive_plant(loaded, kDriveV, 200);
  const SimPlantParams defaults;
  const double period_s = defaults.period_s;
  const Dynamics plain(kPaperTheta), heavy(kLoadedTheta);
  // One period's velocity change against each model's acceleration at its start (the ZOH u).
  const auto one_period = [&a, period_s](std::uint64_t k, const Dynamics& d) {
    const Vector2d predicted = d.acceleration(a.q[k], a.qdot[k], kDriveV) * period_s;
    return ((a.qdot[k + 1] - a.qdot[k]) - predicted).norm() / predicted.norm();
  };
  EXPECT_LT(one_period(99, plain), 0.01);
  EXPECT_GT(one_period(99, heavy), 0.2);
  EXPECT_LT(one_period(100, heavy), 0.01) << "the payload acts from tick 100";
  EXPECT_GT(one_period(100, plain), 0.2);
  EXPECT_EQ(loaded.plant().dynamics().theta(), kLoadedTheta);
  // The mass stays on the arm when the amplifier is disabled; the next start begins without it.
  ASSERT_EQ(loaded.set_enable(false), HalStatus::kOk);
  EXPECT_EQ(loaded.plant().dynamics().theta(), kLoadedTheta);
  ASSERT_EQ(loaded.set_enable(true), HalStatus::kOk);
  EXPECT_EQ(loaded.plant().dynamics().theta(), kPaperTheta);
}

// On a plant with unmodelled effects (stick/slip friction, cogging; ideal amplifier and D/A)
// the loads act on the torque at the joints as on the plain plant: a lost amplifier is a zero
// command on its joint, a push the same as that much more command.
TEST(InjectedLoads, LoadsActOnThePlantWithUnmodelledEffects) {
  SimPlantParams with_effects;
  with_effects.unmodeled.static_friction_V = {0.02, 0.02};
  with_effects.unmodeled.stribeck_velocity_rad_s = {0.02, 0.02};
  with_effects.unmodeled.cogging_V = {0.03, 0.02};
  with_effects.unmodeled.cogging_cycles_per_rev = {28, 28};
  SimFault loss = load_at_100(SimFaultKind::kAmplifierLoss, 0);
  loss.gain = 0.0;
  SimHal lossy(params_with(loss, with_effects));
  const PlantTrack a = drive_plant(lossy, kDriveV, 300);
  SimHal zeroed(with_effects);
  const PlantTrack b = drive_plant(zeroed, kDriveV, 300, [](auto k, SimHal&, Vector2d& u) {
    if (k == 100) u(0) = 0.0;
  });
  EXPECT_EQ(a.q, b.q);
  SimFault push = load_at_100(SimFaultKind::kExternalTorque, 1);
  push.torque_V = 0.3;
  push.duration_periods = 1000;
  SimHal pushed(params_with(push, with_effects));
  const PlantTrack c = drive_plant(pushed, kDriveV, 300);
  SimHal more(with_effects);
  const PlantTrack d = drive_plant(more, kDriveV, 300, [](auto k, SimHal&, Vector2d& u) {
    if (k == 100) u(1) += 0.3;
  });
  EXPECT_EQ(c.q, d.q);
  SimHal plain(with_effects);
  const PlantTrack e = drive_plant(plain, kDriveV, 300);
  EXPECT_NE(a.q[150], e.q[150]);
  EXPECT_NE(c.q[150], e.q[150]);
}

}  // namespace
}  // namespace armctl
