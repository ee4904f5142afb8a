// The fit's residual against its floor and its structure tests (identification/residual_check.h):
// a clean run of the model itself gives a residual at its floor and no warning; runs whose arm
// had an effect the model lacks, while the telemetry logged the commanded u, are named: torque
// ripple (with its cycles per revolution), breakaway friction, a delayed output.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <deque>
#include <functional>
#include <string>

#include "hal/hal.h"
#include "hal/sim/sim_config.h"
#include "hal/sim/sim_plant.h"
#include "identification/fit.h"
#include "runtime/control_core.h"
#include "unit/identification/identification_bench.h"

namespace armctl {
namespace residual_check_test {

using identification_test::designed_config;
using identification_test::designed_fit;

// An extra voltage on the plant's drive, from its state and the voltage it receives [V].
using ExtraDrive = std::function<Eigen::Vector2d(const SimPlant&, const Eigen::Vector2d&)>;

// The simulated arm with an effect the model lacks: the plant receives the written u
// `delay_ticks` periods late, plus `extra`; the telemetry logs the written u.
class DisturbedHal final : public Hal {
 public:
  DisturbedHal(const SimPlantParams& p, ExtraDrive extra, std::size_t delay_ticks)
      : plant_(p), extra_(std::move(extra)), delay_ticks_(delay_ticks) {}
  [[nodiscard]] const char* name() const noexcept override { return "disturbed"; }
  void on_tick(std::uint64_t k) noexcept override {
    if (!started_) {
      started_ = true;
      plant_k_ = k;
      return;
    }
    for (; plant_k_ < k; ++plant_k_) {
      written_.push_back(held_u_);
      if (written_.size() > delay_ticks_ + 1) written_.pop_front();
      const Eigen::Vector2d u = written_.front();
      plant_.step(u + (extra_ ? extra_(plant_, u) : Eigen::Vector2d::Zero()));
    }
  }
  [[nodiscard]] HalStatus read(HalReading& out) noexcept override {
    plant_.measure(out);
    return HalStatus::kOk;
  }
  [[nodiscard]] HalStatus write(const Eigen::Vector2d& u_V) noexcept override {
    held_u_ = u_V;
    return HalStatus::kOk;
  }
  [[nodiscard]] HalStatus write_zero() noexcept override {
    held_u_.setZero();
    return HalStatus::kOk;
  }
  [[nodiscard]] Eigen::Vector2d reference_posture() const noexcept override {
    return plant_.params().q0_rad;
  }

 private:
  SimPlant plant_;
  ExtraDrive extra_;
  std::size_t delay_ticks_;
  std::deque<Eigen::Vector2d> written_;
  Eigen::Vector2d held_u_ = Eigen::Vector2d::Zero();
  std::uint64_t plant_k_ = 0;
  bool started_ = false;
};

// The designed excitation run on the disturbed arm, fitted.
FitResult disturbed_fit(const ExtraDrive& extra, std::size_t delay_ticks, double duration_s) {
  const Config& c = designed_config();
  DisturbedHal hal(sim_plant_params(c.plant, c.loop.period_s), extra, delay_ticks);
  ControlCore core(c, hal);
  core.prime();
  core.command(Command::kStart);
  Telemetry t;
  t.path = "disturbed.csv";
  t.has_joint_angles = true;
  const auto n = static_cast<std::uint64_t>(std::llround(duration_s / c.loop.period_s));
  TickRecord rec;
  for (std::uint64_t k = 0; k <= n; ++k) {
    core.tick(k, rec);
    EXPECT_NE(rec.state, LoopState::kFault) << "at tick " << k;
    t.rows.push_back(rec);
  }
  return identify({t}, IdentificationOptions{}, Kinematics(c.model));
}

void print_figures(const char* what, const FitResult& f) {
  for (int j = 0; j < 2; ++j) {
    const JointResidual& r = f.residual.joint[j];
    for (const ResidualStructure* s : {&r.fit, &r.floor}) {
      std::printf(
          "[ figures  ] %s joint %d %s: rms %.4g V, slow %.4g V, ripple n %d share %.3f amp "
          "%.3g V, rate share %.3f delay %.3g ms\n",
          what, j + 1, s == &r.fit ? "run  " : "floor", s->rms_V, s->slow_rms_V,
          s->ripple_cycles_per_rev, s->ripple_share, s->ripple_amplitude_V, s->rate_share,
          1e3 * s->delay_s);
    }
    std::printf("[ figures  ] %s joint %d: residual to floor %.3f, slow to floor %.3f\n", what,
                j + 1, r.ratio, r.fit.slow_rms_V / r.floor.slow_rms_V);
  }
  for (const std::string& w : f.id.warnings) std::printf("[ figures  ] warning: %s\n", w.c_str());
}

bool has_warning(const FitResult& f, const std::string& words) {
  for (const std::string& w : f.id.warnings) {
    if (w.find(words) != std::string::npos) return true;
  }
  return false;
}

TEST(IdentificationResidual, ACleanRunIsAtItsFloorAndWarnsOfNothing) {
  const FitResult& f = designed_fit();
  print_figures("clean", f);
  ASSERT_TRUE(f.residual.made);
  for (int j = 0; j < 2; ++j) {
    EXPECT_GE(f.residual.joint[j].ratio, 0.5) << "joint " << j + 1;
    EXPECT_LE(f.residual.joint[j].ratio, 2.0) << "joint " << j + 1;
    EXPECT_DOUBLE_EQ(f.residual.joint[j].fit.rms_V, f.joint[j].residual_rms_V);
  }
  EXPECT_TRUE(f.id.warnings.empty()) << f.id.warnings.front();
  EXPECT_TRUE(f.id.consistent);
}

TEST(IdentificationResidual, NamesTorqueRippleAndItsCyclesPerRevolution) {
  constexpr int kCycles = 6;
  const FitResult f = disturbed_fit(
      [](const SimPlant& p, const Eigen::Vector2d&) {
        return Eigen::Vector2d(0.05 * std::sin(kCycles * p.q()(0)), 0.0);
      },
      0, 62.0);
  print_figures("ripple", f);
  EXPECT_EQ(f.residual.joint[0].fit.ripple_cycles_per_rev, kCycles);
  EXPECT_TRUE(has_warning(f,
                          "joint 1's residual is periodic in its angle, 6 cycles per "
                          "revolution"));
  EXPECT_FALSE(has_warning(f, "joint 2's residual is periodic"));
  EXPECT_FALSE(has_warning(f, "du/dt"));
  EXPECT_FALSE(has_warning(f, "breakaway"));
}

TEST(IdentificationResidual, NamesBreakawayFriction) {
  const FitResult f = disturbed_fit(
      [](const SimPlant& p, const Eigen::Vector2d&) {
        Eigen::Vector2d v = p.qdot();
        for (int j = 0; j < 2; ++j) {
          const double x = v(j) / 0.1;
          v(j) = -0.1 * std::exp(-x * x) * (v(j) > 0.0 ? 1.0 : (v(j) < 0.0 ? -1.0 : 0.0));
        }
        return v;
      },
      0, 62.0);
  print_figures("breakaway", f);
  EXPECT_TRUE(has_warning(f, "breakaway (static, Stribeck) friction"));
  EXPECT_FALSE(has_warning(f, "torque ripple"));
  EXPECT_FALSE(has_warning(f, "du/dt"));
}

TEST(IdentificationResidual, NamesADelayedOutput) {
  const FitResult f = disturbed_fit(nullptr, 3, 62.0);
  print_figures("delay", f);
  EXPECT_TRUE(has_warning(f, "an amplifier's lag or an output delay"));
  for (int j = 0; j < 2; ++j) EXPECT_NEAR(f.residual.joint[j].fit.delay_s, 3e-3, 1e-3);
  EXPECT_FALSE(has_warning(f, "torque ripple"));
  EXPECT_FALSE(has_warning(f, "breakaway"));
}

}  // namespace residual_check_test
}  // namespace armctl
