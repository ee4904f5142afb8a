// A closed loop through a fake comedi_test (AI k reads AO k) with the daemon's ControlCore:
// the contour must match the simulated backend's.
#ifdef ARMCTL_HAVE_COMEDI
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "hal/sim/sim_plant.h"
#include "runtime/control_core.h"
#include "runtime/offline_sim.h"
#include "support/comedi_fixtures.h"

namespace armctl::comedi {
namespace {

using test::kCount;
using test::kDeg;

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
  ComediHal hal(cfg.hal.comedi, std::make_unique<test::BorrowedDevice>(f));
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
