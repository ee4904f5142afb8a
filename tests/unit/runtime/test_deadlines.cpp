// Deadline arithmetic: the next period, or whole periods skipped after an overrun.
#include <gtest/gtest.h>

#include "runtime/loop_clock.h"

namespace armctl {
namespace {

TEST(Deadlines, OnTimeGoesToTheNextPeriod) {
  const DeadlinePlan p = plan_next_deadline(1000, 100, 5, 1599);
  EXPECT_FALSE(p.overrun);
  EXPECT_EQ(p.next_k, 6u);
  EXPECT_EQ(p.skipped, 0u);
}

TEST(Deadlines, OverrunSkipsWholePeriodsNeverBursts) {
  // Tick 5 (deadline 1500) ended at 1830: deadlines 1600, 1700, 1800 have passed.
  const DeadlinePlan p = plan_next_deadline(1000, 100, 5, 1830);
  EXPECT_TRUE(p.overrun);
  EXPECT_EQ(p.next_k, 9u);  // 1900: the first deadline still ahead
  EXPECT_EQ(p.skipped, 3u);
  // Ending exactly on the next deadline is an overrun (that deadline cannot be met).
  const DeadlinePlan q = plan_next_deadline(1000, 100, 5, 1600);
  EXPECT_TRUE(q.overrun);
  EXPECT_EQ(q.next_k, 7u);
  EXPECT_EQ(q.skipped, 1u);
}

}  // namespace
}  // namespace armctl
