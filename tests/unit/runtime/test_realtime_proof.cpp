// The real-time rules, proven over a long run rather than a few ticks: 10^6 ticks of the
// daemon's own loop (PeriodicLoop -> ControlCore -> SimHal -> telemetry ring) on a virtual
// clock make no heap allocation and no page fault after warm-up. The daemon checks the same two
// counters over a 60 s real-time run (tests/e2e/realtime_proof.sh).
#include <gtest/gtest.h>
#include <sys/mman.h>

#include <cstdint>
#include <string>

#include "config/config.h"
#include "hal/sim/sim_plant.h"
#include "runtime/control_core.h"
#include "runtime/offline_sim.h"
#include "runtime/periodic_loop.h"
#include "runtime/rt_setup.h"
#include "runtime/spsc_ring.h"
#include "support/alloc_counter.h"
#include "support/sim_loop.h"
#include "support/test_support.h"

namespace armctl {
namespace {

TEST(RealTimeProof, MillionTicksAllocateNothingAndFaultNoPageAfterWarmUp) {
  ARMCTL_SKIP_IF_ALLOCATIONS_UNCOUNTED();
  const auto cfg = test::shipped_sim_config();
  ASSERT_TRUE(cfg);
  test::SimLoop sim(cfg, 4096, 64);
  SpscRing<TickRecord>& telemetry = sim.telemetry;
  SpscRing<LoopEvent>& events = sim.events;
  PeriodicLoop& loop = sim.loop;

  std::uint64_t drained = 0;
  TickRecord last{};
  const auto drain = [&] {
    TickRecord r;
    while (telemetry.pop(r)) {
      last = r;
      ++drained;
    }
    LoopEvent e;
    while (events.pop(e)) {
    }
  };
  // Warm-up: more ticks than the ring holds, so every slot and every stack page the tick uses
  // has been touched once.
  constexpr std::uint64_t kChunk = 1000;
  for (int i = 0; i < 10; ++i) {
    loop.run_ticks(kChunk);
    drain();
  }
  const std::uint64_t allocs_before = test::allocations_on_this_thread();
  const PageFaults faults_before = thread_page_faults();

  constexpr std::uint64_t kTicks = 1'000'000;
  for (std::uint64_t done = 0; done < kTicks; done += kChunk) {
    loop.run_ticks(kChunk);
    drain();
  }

  const std::uint64_t allocs = test::allocations_on_this_thread() - allocs_before;
  const PageFaults faults_after = thread_page_faults();
  EXPECT_EQ(allocs, 0u);
  EXPECT_EQ(faults_after.minor - faults_before.minor, 0);
  EXPECT_EQ(faults_after.major - faults_before.major, 0);
  // The run really was 10^6 ticks of tracking, every one of them recorded.
  EXPECT_EQ(loop.counters().ticks.load(), kTicks + 10 * kChunk);
  EXPECT_EQ(drained, kTicks + 10 * kChunk);
  EXPECT_EQ(loop.counters().telemetry_dropped.load(), 0u);
  EXPECT_EQ(loop.counters().overruns.load(), 0u);
  EXPECT_EQ(last.state, LoopState::kRunning) << to_string(last.fault);
  EXPECT_GT(last.t_s, 1000.0);
  RecordProperty("ticks", std::to_string(kTicks));
  RecordProperty("allocations", std::to_string(allocs));
  RecordProperty("minor_faults", std::to_string(faults_after.minor - faults_before.minor));
}

// The same rules on the realistic bench (config/bench-realistic.yaml: stick/slip friction,
// cogging, amplifier lag, D/A steps) with a payload, a push and a weakened amplifier firing
// inside the counted ticks: the plant's effects and the loads allocate nothing either.
TEST(RealTimeProof, TheRealisticBenchAndItsLoadsAllocateNothing) {
  ARMCTL_SKIP_IF_ALLOCATIONS_UNCOUNTED();
  std::string text = test::file_text(test::source_path("config/bench-realistic.yaml"));
  const std::string none = "  faults: []";
  ASSERT_NE(text.find(none), std::string::npos);
  text.replace(text.find(none), none.size(),
               "  faults: [{kind: payload, at_s: 1.0, theta: [0.0720, 0.0060, 0.0055, 0.0240, "
               "0.0350, 0.0260, 0.0070, 0.0071, 0.0571, 0.0067, 0.0554, 0.0105]}, "
               "{kind: external_torque, at_s: 1.5, joint: 2, torque_V: 1.0, duration_s: 0.05}, "
               "{kind: amplifier_loss, at_s: 2.0, joint: 1, gain: 0.8}]");
  const ConfigResult r = parse_config(text, "bench-realistic.yaml");
  ASSERT_TRUE(r.config) << (r.errors.empty() ? "" : r.errors[0]);
  test::SimLoop sim(r.config, 4096, 64);
  TickRecord last{};
  const auto drain = [&] {
    TickRecord rec;
    while (sim.telemetry.pop(rec)) last = rec;
    LoopEvent e;
    while (sim.events.pop(e)) {
    }
  };
  sim.loop.run_ticks(500);  // warm-up, before any load is due
  drain();
  const std::uint64_t allocs_before = test::allocations_on_this_thread();
  for (int i = 0; i < 30; ++i) {  // to 3.5 s: every load has fired
    sim.loop.run_ticks(100);
    drain();
  }
  EXPECT_EQ(test::allocations_on_this_thread() - allocs_before, 0u);
  EXPECT_EQ(last.state, LoopState::kRunning) << to_string(last.fault);
  EXPECT_NE(sim.hal.plant().drive_gain()(0), 1.0) << "the amplifier loss did not fire";
}

// The two counters can see what they are meant to see: otherwise the proof above proves nothing.
TEST(RealTimeProof, TheCountersSeeAnAllocationAndAPageFault) {
  ARMCTL_SKIP_IF_ALLOCATIONS_UNCOUNTED();
  const std::uint64_t a0 = test::allocations_on_this_thread();
  // The malloc family is counted, not only operator new. Stored through volatile: the compiler
  // may otherwise drop a malloc/free pair.
  void* volatile p = std::malloc(24);
  std::free(p);
  EXPECT_EQ(test::allocations_on_this_thread() - a0, 1u);

  const PageFaults f0 = thread_page_faults();
  constexpr std::size_t kBytes = 1 << 20;
  void* m = mmap(nullptr, kBytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  ASSERT_NE(m, MAP_FAILED);
  static_cast<volatile char*>(m)[0] = 1;  // first touch of a fresh page: a minor fault
  EXPECT_GE(thread_page_faults().minor - f0.minor, 1);
  munmap(m, kBytes);
}

}  // namespace
}  // namespace armctl
