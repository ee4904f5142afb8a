// What the supervisor says of the loop's events (daemon/loop_events.h).
#include <gtest/gtest.h>

#include "daemon/loop_events.h"

namespace armctl {
namespace daemon_events_test {

LoopEvent event_at(std::uint64_t tick, LoopState s, FaultCode f = FaultCode::kNone) {
  return LoopEvent{.tick = tick, .state = s, .fault = f};
}

TEST(DaemonEvents, StateChangeIsLoggedOnceAndNotified) {
  const EventReport r =
      describe_event(event_at(7, LoopState::kRunning), LoopState::kReady, "sim", "");
  ASSERT_EQ(r.lines.size(), 1u);
  EXPECT_FALSE(r.lines[0].error);
  EXPECT_EQ(r.lines[0].text, "tick 7: state Running");
  EXPECT_EQ(r.notify, "STATUS=Running");
  // The same state again: nothing logged, still notified.
  const EventReport again =
      describe_event(event_at(8, LoopState::kRunning), LoopState::kRunning, "sim", "");
  EXPECT_TRUE(again.lines.empty());
  EXPECT_EQ(again.notify, "STATUS=Running");
}

TEST(DaemonEvents, HalFaultIsAnErrorWithTheHalsOwnWords) {
  const EventReport r = describe_event(event_at(9, LoopState::kFault, FaultCode::kHalRead),
                                       LoopState::kRunning, "comedi", "comedi_do_insnlist: EIO");
  ASSERT_EQ(r.lines.size(), 2u);
  EXPECT_TRUE(r.lines[0].error);
  EXPECT_EQ(r.lines[0].text, std::string("tick 9: FAULT: ") + to_string(FaultCode::kHalRead) +
                                 "; outputs at 0 V, latched until clear-fault");
  EXPECT_TRUE(r.lines[1].error);
  EXPECT_EQ(r.lines[1].text, "HAL comedi: comedi_do_insnlist: EIO");
  EXPECT_EQ(r.notify, std::string("STATUS=Fault: ") + to_string(FaultCode::kHalRead));
}

TEST(DaemonEvents, ConfigurationTakenIsSaidBeforeTheState) {
  LoopEvent ev = event_at(11, LoopState::kReady);
  ev.config_applied = true;
  ev.config_version = 3;
  const EventReport r = describe_event(ev, LoopState::kReady, "sim", "");
  ASSERT_EQ(r.lines.size(), 1u);
  EXPECT_EQ(r.lines[0].text, "tick 11: configuration version 3 in force");
}

}  // namespace daemon_events_test
}  // namespace armctl
