// armctld's logging and systemd helpers (daemon/daemon_log.h): nothing logged can forge a line
// or send a terminal escape; the real-time steps' verdict; the watchdog's pacing.
#include <gtest/gtest.h>
#include <spdlog/logger.h>
#include <spdlog/sinks/ostream_sink.h>

#include <chrono>
#include <sstream>
#include <string>

#include "daemon/daemon_log.h"

namespace armctl {
namespace daemon_log_test {

// A logger writing "%v\n" through a PrintableSink into out.
std::shared_ptr<spdlog::logger> printable_logger(std::ostringstream& out) {
  auto inner = std::make_shared<spdlog::sinks::ostream_sink_mt>(out);
  auto log =
      std::make_shared<spdlog::logger>("printable-test", std::make_shared<PrintableSink>(inner));
  log->set_pattern("%v");
  return log;
}

TEST(DaemonLog, ControlCharactersFromOutsideAreEscapedCleanLinesUntouched) {
  std::ostringstream out;
  auto log = printable_logger(out);
  log->info("reload of {} rejected", "evil\n12:00:00 info forged\x1b[2J");
  log->info("clean line: {}", "config/sim.yaml");
  log->flush();
  const std::string text = out.str();
  EXPECT_EQ(text.find('\x1b'), std::string::npos) << text;
  // One line each: the newline inside the first message is escaped, not written.
  const auto first_end = text.find('\n');
  ASSERT_NE(first_end, std::string::npos);
  EXPECT_EQ(text.substr(first_end + 1), "clean line: config/sim.yaml\n");
  EXPECT_NE(text.substr(0, first_end).find("forged"), std::string::npos);
  EXPECT_EQ(text.rfind("reload of evil", 0), 0u) << text;
}

TEST(DaemonLog, RealTimeStepsAreOkOnlyIfEveryOneIs) {
  EXPECT_TRUE(log_rt_steps({{"mlockall", true, "64 MiB"}, {"affinity", true, "CPU 1"}}, true));
  EXPECT_FALSE(log_rt_steps({{"mlockall", true, "64 MiB"}, {"SCHED_FIFO", false, "EPERM"}}, false));
  EXPECT_TRUE(log_rt_steps({}, true));
}

TEST(DaemonLog, HousekeepingStepNamesTheCpusOrTheError) {
  CpuPlan plan;
  plan.loop_cpu = 1;
  plan.allowed = {0, 1};
  plan.housekeeping = {0};
  const RtStep ok = housekeeping_step(plan, 0);
  EXPECT_TRUE(ok.ok);
  EXPECT_EQ(ok.name, "housekeeping affinity");
  EXPECT_EQ(ok.detail, "supervisor, telemetry, stream, logger on CPUs 0");
  plan.shared = true;
  EXPECT_NE(housekeeping_step(plan, 0).detail.find("(the loop's CPU is the only one: shared)"),
            std::string::npos);
  const RtStep failed = housekeeping_step(plan, EINVAL);
  EXPECT_FALSE(failed.ok);
  EXPECT_EQ(failed.detail, "CPUs 0: Invalid argument");
}

TEST(DaemonLog, WatchdogPingsAtHalfItsIntervalAndOnlyWhileTheLoopTicks) {
  using namespace std::chrono_literals;
  const auto t0 = Watchdog::Clock::time_point{} + 100s;
  Watchdog dog(1'000'000, t0);  // WatchdogSec=1
  EXPECT_FALSE(dog.ping_due(10, t0 + 400ms)) << "before half the interval";
  EXPECT_TRUE(dog.ping_due(10, t0 + 500ms));
  EXPECT_FALSE(dog.ping_due(20, t0 + 900ms)) << "half an interval since the last ping not over";
  EXPECT_FALSE(dog.ping_due(10, t0 + 2s)) << "a loop that made no progress gets no ping";
  EXPECT_TRUE(dog.ping_due(11, t0 + 2s));
  Watchdog none(0, t0);
  EXPECT_FALSE(none.ping_due(5, t0 + 10s)) << "no watchdog asked for";
}

}  // namespace daemon_log_test
}  // namespace armctl
