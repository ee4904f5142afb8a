// What armctld prints for a person (daemon/run_text.h): the live line and the exit summary,
// from constructed figures.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "daemon/run_text.h"

namespace armctl {
namespace daemon_run_text_test {

LiveFigures tracking_live_figures() {
  LiveFigures f;
  f.uptime_s = 12.04;
  f.state = LoopState::kRunning;
  f.tick = 12000;
  f.t_s = 12.0;
  f.ec_m = -0.000123;
  f.contour_pp_m = 0.000456;
  f.etrack_m = 0.000789;
  f.latency_p99_us = 17.4;
  f.exec_p99_us = 9.6;
  f.overruns = 2;
  f.telemetry_dropped = 5;
  return f;
}

TEST(DaemonRunText, LiveLineShowsTheFigures) {
  EXPECT_EQ(live_line_text(tracking_live_figures()),
            "[   12.0 s] Running     tick    12000  t  12.00 s  ec -0.000123 m  p-p 0.000456 m  "
            "track 0.000789 m  latency p99   17 us  exec p99  10 us  overruns 2  drops 5\n");
}

TEST(DaemonRunText, LiveLineNamesEveryStateInOneColumn) {
  LiveFigures f = tracking_live_figures();
  for (const LoopState s :
       {LoopState::kReady, LoopState::kApproaching, LoopState::kRunning, LoopState::kStopping,
        LoopState::kHolding, LoopState::kReleasing, LoopState::kFault}) {
    f.state = s;
    const std::string line = live_line_text(f);
    EXPECT_EQ(line.find(std::string("] ") + to_string(s) + " "), 10u) << line;
    EXPECT_EQ(line.find(" tick "), 23u) << line;  // the columns after it do not move
  }
}

TEST(DaemonRunText, LiveLineBeforeTheSettleTimeSaysSettling) {
  LiveFigures f = tracking_live_figures();
  f.contour_pp_m = NAN;
  const std::string s = live_line_text(f);
  EXPECT_NE(s.find("p-p (settling)   track"), std::string::npos) << s;
}

TEST(DaemonRunText, ExitSummaryHasEveryLineWithItsFigures) {
  ExitFigures f;
  f.uptime_s = 30.06;
  f.ticks = 30000;
  f.state = LoopState::kReady;
  f.settle_s = 2.0;
  f.contour_pp_m = 0.0012;
  f.contour_rms_m = 0.0003;
  f.track_max_m = 0.0021;
  f.track_rms_m = 0.0011;
  f.latency_us = {1.5, 4.25, 4.0, 12.0, 20.0, 33.5, 30000, 0};
  f.exec_us = {2.5, 3.25, 3.0, 8.0, 9.0, 11.5, 30000, 0};
  f.overruns = 1;
  f.missed_periods = 0;
  f.telemetry_dropped = 0;
  f.rows_written = 30000;
  f.loop_allocations = 0;
  f.loop_page_faults = {3, 0};
  EXPECT_EQ(exit_summary_text(f),
            "armctld: stopped at 0 V after 30.1 s, 30000 ticks, state Ready\n"
            "  contouring error after 2 s: p-p 0.001200 m, rms 0.000300 m\n"
            "  tracking error |y_d - y|: max 0.002100 m, rms 0.001100 m\n"
            "  wake-up latency [us]: min 1.5  mean 4.2  p50 4  p99 12  p99.9 20  max 33.5\n"
            "  execution time  [us]: min 2.5  mean 3.2  p50 3  p99 8  p99.9 9  max 11.5\n"
            "  overruns 1, missed periods 0, telemetry dropped 0, rows written 30000\n"
            "  loop thread: 0 allocations, 3 minor / 0 major page faults while running\n");
  f.loop_allocations.reset();
  EXPECT_NE(exit_summary_text(f).find("loop thread: (not counted: sanitizer build) allocations"),
            std::string::npos);
}

}  // namespace daemon_run_text_test
}  // namespace armctl
