// The loop's thread (daemon/loop_thread.h): set up and ready before it runs anything, runs only
// once released, named for ps -L, and its allocations and page faults counted from its start.
#include <gtest/gtest.h>
#include <pthread.h>

#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "daemon/loop_thread.h"
#include "runtime/alloc/alloc_hook.h"

namespace armctl {
namespace loop_thread_test {

TEST(LoopThread, RunsOnlyOnceReleasedNamedAndCounted) {
  std::atomic<int> runs{0};
  char name[16] = {};
  // Kept past run(), so that no allocation in it can be elided.
  std::vector<std::unique_ptr<std::vector<int>>> kept;
  LoopThread t;
  const std::vector<RtStep> steps = t.start(
      [&] {
        pthread_getname_np(pthread_self(), name, sizeof name);
        // Heap allocations while running: the counter must see them.
        for (int i = 0; i < 3; ++i) kept.push_back(std::make_unique<std::vector<int>>(1000, i));
        runs.fetch_add(1);
      },
      /*priority=*/1, /*cpu=*/-1, /*stack_prefault=*/64u << 10);
  EXPECT_FALSE(steps.empty()) << "the set-up's steps, whether they succeeded or not";
  EXPECT_EQ(runs.load(), 0) << "nothing runs before release()";
  EXPECT_TRUE(t.page_faults().has_value()) << "the thread's counters in /proc";
  t.release();
  t.join();
  EXPECT_EQ(runs.load(), 1);
  EXPECT_EQ(std::string(name), "armctl-loop");
  const std::optional<PageFaults> f = t.page_faults();
  ASSERT_TRUE(f.has_value()) << "final after join";
  EXPECT_EQ(f->minor, t.final_page_faults().minor);
  EXPECT_GE(f->minor, 0);
  if (allocations_counted()) {
    ASSERT_TRUE(t.allocations().has_value());
    EXPECT_GE(*t.allocations(), 6u) << "3 vectors, each an object and its buffer";
  } else {
    EXPECT_FALSE(t.allocations().has_value()) << "a sanitizer build counts nothing";
  }
}

TEST(LoopThread, JoinWithoutStartAndTwiceIsHarmless) {
  LoopThread idle;
  idle.join();
  LoopThread t;
  (void)t.start([] {}, 1, -1, 4096);
  t.release();
  t.join();
  t.join();
}

}  // namespace loop_thread_test
}  // namespace armctl
