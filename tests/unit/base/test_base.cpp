// The bottom room's pieces: signals taken from a descriptor (and the mask given back), the
// guarded main's messages and exit status, the JSON wrapper's text for bytes that are not
// UTF-8, the monotonic clock's absolute sleep.
#include <gtest/gtest.h>
#include <pthread.h>

#include <csignal>
#include <stdexcept>
#include <string>

#include "base/guarded_main.h"
#include "base/json.h"
#include "base/monotonic_clock.h"
#include "base/stop_signals.h"

namespace armctl {
namespace {

bool blocked_now(int signal) {
  sigset_t mask;
  pthread_sigmask(SIG_BLOCK, nullptr, &mask);
  return sigismember(&mask, signal) == 1;
}

TEST(StopSignals, TakesARaisedSignalFromItsDescriptorAndGivesTheMaskBack) {
  ASSERT_FALSE(blocked_now(SIGTERM));
  {
    const StopSignals stop;
    EXPECT_TRUE(blocked_now(SIGTERM));
    EXPECT_TRUE(blocked_now(SIGINT));
    EXPECT_EQ(stop.take(), 0);
    // Blocked in this thread and read from the descriptor: it never ends the thread.
    // NOLINTNEXTLINE(bugprone-bad-signal-to-kill-thread)
    ASSERT_EQ(pthread_kill(pthread_self(), SIGTERM), 0);
    EXPECT_EQ(stop.wait(std::chrono::seconds(1)), SIGTERM);
    ASSERT_EQ(pthread_kill(pthread_self(), SIGINT), 0);
    EXPECT_EQ(stop.take(), SIGINT);
    EXPECT_EQ(stop.wait(std::chrono::nanoseconds(0)), 0);
  }
  EXPECT_FALSE(blocked_now(SIGTERM));
  EXPECT_FALSE(blocked_now(SIGINT));
}

TEST(StopSignals, BlockSignalsToFdTakesTheSignalsItWasGiven) {
  sigset_t before;
  UniqueFd fd = block_signals_to_fd({SIGUSR1}, &before);
  ASSERT_TRUE(fd.valid());
  EXPECT_TRUE(blocked_now(SIGUSR1));
  ASSERT_EQ(pthread_kill(pthread_self(), SIGUSR1), 0);
  EXPECT_EQ(take_signal(fd.get()), SIGUSR1);
  EXPECT_EQ(take_signal(fd.get()), 0);
  pthread_sigmask(SIG_SETMASK, &before, nullptr);
}

TEST(GuardedMain, ReturnsTheBodysStatusElseTwoWithTheMessage) {
  EXPECT_EQ(guarded_main("prog", [] { return 7; }), 7);
  testing::internal::CaptureStderr();
  EXPECT_EQ(guarded_main("prog", []() -> int { throw std::runtime_error("out of memory"); }), 2);
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "prog: out of memory\n");
  testing::internal::CaptureStderr();
  EXPECT_EQ(guarded_main("prog", []() -> int { throw 42; }), 2);
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "prog: unknown error\n");
}

TEST(Json, TextReplacesBytesThatAreNotUtf8AndKeepsTheOrderOfMembers) {
  Json j{{"z", 1}, {"a", "x\xFFy"}};
  EXPECT_EQ(json_text(j), "{\"z\":1,\"a\":\"x\xEF\xBF\xBDy\"}");
  EXPECT_EQ(json_text(json_pair(1.5, -2.0)), "[1.5,-2.0]");
}

TEST(MonotonicClock, SleepsUntilTheAbsoluteDeadline) {
  const std::int64_t t0 = monotonic_ns();
  sleep_until_monotonic_ns(t0 + 2'000'000);
  EXPECT_GE(monotonic_ns() - t0, 2'000'000);
}

}  // namespace
}  // namespace armctl
