// The backend factory: the sim backend is the one that injects faults into the core
// (plant.faults corrupt_parameter); any other backend gives the core none.
#include <gtest/gtest.h>

#include <memory>

#include "daemon/backends.h"
#include "hal/sim/sim_plant.h"
#include "support/fake_hal.h"
#include "support/test_support.h"

namespace armctl {
namespace {

TEST(Backends, OnlyTheSimBackendInjectsFaultsIntoTheCore) {
  const auto cfg = test::shipped_sim_config();
  const std::unique_ptr<Hal> sim = make_hal(*cfg);
  auto* sim_hal = dynamic_cast<SimHal*>(sim.get());
  ASSERT_NE(sim_hal, nullptr) << "hal.backend sim builds the SimHal";
  EXPECT_EQ(injected_faults(*sim), static_cast<FaultInjector*>(sim_hal));
  test::FakeHal other;
  EXPECT_EQ(injected_faults(other), nullptr);
}

}  // namespace
}  // namespace armctl
