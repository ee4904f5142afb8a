// Which CPU the loop gets and where every other thread goes (runtime/cpu_sets.h).
#include <gtest/gtest.h>

#include <thread>
#include <vector>

#include "config/config.h"
#include "runtime/cpu_sets.h"

namespace armctl {
namespace {

TEST(CpuPlan, AutoTakesTheLastAllowedCpuAndLeavesTheRestToHousekeeping) {
  const CpuPlan p = plan_cpus(LoopConfig::kCpuAuto, {3, 0, 1});
  EXPECT_EQ(p.loop_cpu, 3);
  EXPECT_EQ(p.allowed, (std::vector<int>{0, 1, 3}));
  EXPECT_EQ(p.housekeeping, (std::vector<int>{0, 1}));
  EXPECT_FALSE(p.shared);
}

TEST(CpuPlan, AutoOnOneCpuPinsNothing) {
  const CpuPlan p = plan_cpus(LoopConfig::kCpuAuto, {2});
  EXPECT_EQ(p.loop_cpu, -1);
  EXPECT_EQ(p.housekeeping, (std::vector<int>{2}));
  EXPECT_FALSE(p.shared) << "nothing is pinned, so nothing is shared with a pinned loop";
}

TEST(CpuPlan, AnExplicitCpuIsKeptAndTakenOutOfHousekeeping) {
  const CpuPlan p = plan_cpus(0, {0, 1});
  EXPECT_EQ(p.loop_cpu, 0);
  EXPECT_EQ(p.housekeeping, (std::vector<int>{1}));
}

TEST(CpuPlan, MinusOneIsNotPinned) {
  const CpuPlan p = plan_cpus(-1, {0, 1});
  EXPECT_EQ(p.loop_cpu, -1);
  EXPECT_EQ(p.housekeeping, (std::vector<int>{0, 1}));
}

TEST(CpuPlan, TheLoopsOnlyCpuIsSharedAndSaidSo) {
  const CpuPlan p = plan_cpus(1, {1});
  EXPECT_EQ(p.loop_cpu, 1);
  EXPECT_EQ(p.housekeeping, (std::vector<int>{1}));
  EXPECT_TRUE(p.shared);
}

TEST(CpuPlan, ListsInTheKernelsNotation) {
  EXPECT_EQ(cpu_list_text({}), "");
  EXPECT_EQ(cpu_list_text({0}), "0");
  EXPECT_EQ(cpu_list_text({0, 1, 2, 5, 7, 8}), "0-2,5,7-8");
}

// A thread restricted to a set creates threads restricted to it (the daemon relies on this:
// the supervisor narrows itself before the logger and the writer start).
TEST(CpuPlan, ThreadsInheritTheirCreatorsCpus) {
  const std::vector<int> before = allowed_cpus();
  ASSERT_FALSE(before.empty());
  std::vector<int> seen_by_child;
  std::thread narrowing([&] {
    ASSERT_EQ(set_thread_cpus({before.front()}), 0);
    std::thread child([&] { seen_by_child = allowed_cpus(); });
    child.join();
  });
  narrowing.join();
  EXPECT_EQ(seen_by_child, (std::vector<int>{before.front()}));
  EXPECT_EQ(allowed_cpus(), before) << "only the narrowing thread changed";
}

}  // namespace
}  // namespace armctl
