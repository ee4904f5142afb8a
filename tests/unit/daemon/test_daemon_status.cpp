// The status reply's text (daemon/status.h) from a constructed state: each field with its value.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "daemon/status.h"
#include "support/test_support.h"

namespace armctl {
namespace daemon_status_test {

StatusView running_status_view(const Config& cfg) {
  StatusView v;
  v.state = LoopState::kRunning;
  v.fault = FaultCode::kNone;
  v.have_record = true;
  v.record.tick = 4242;
  v.record.t_s = 4.242;
  v.record.q = {0.5, 1.5};
  v.ticks_run = 4243;
  v.overruns = 3;
  v.missed_periods = 2;
  v.telemetry_dropped = 1;
  v.telemetry_rows = 4000;
  v.telemetry_file = "/tmp/run.csv";
  v.blackboxes = 0;
  v.loop_allocations = 0;
  v.loop_page_faults = PageFaults{7, 1};
  v.cpus.loop_cpu = 1;
  v.cpus.allowed = {0, 1};
  v.cpus.housekeeping = {0};
  v.hal = "sim";
  v.config = &cfg;
  v.started_config_file = "started.yaml";
  v.config_version = 2;
  v.config_applied_tick = 1000;
  v.settle_s = 2.0;
  return v;
}

TEST(DaemonStatus, ConstructedStateGivesItsFieldsAndValues) {
  const auto cfg = test::shipped_sim_config();
  ASSERT_TRUE(cfg);
  const std::string s = status_json(running_status_view(*cfg));
  EXPECT_EQ(s.front(), '{');
  EXPECT_EQ(s.back(), '}');
  for (const std::string& field :
       std::vector<std::string>{"\"ok\":true",
                                "\"state\":\"Running\"",
                                "\"fault\":\"none\"",
                                "\"tick\":4242",
                                "\"ticks_run\":4243",
                                "\"overruns\":3",
                                "\"missed_periods\":2",
                                "\"telemetry_dropped\":1",
                                "\"telemetry_rows\":4000",
                                "\"telemetry_file\":\"/tmp/run.csv\"",
                                "\"loop_allocations\":0",
                                "\"loop_page_faults\":{\"minor\":7,\"major\":1}",
                                "\"loop_cpu\":1",
                                "\"housekeeping_cpus\":\"0\"",
                                "\"hal\":\"sim\"",
                                "\"controller\":\"synthetic-velocity\"",
                                "\"started_config_file\":\"started.yaml\"",
                                "\"config_version\":2",
                                "\"config_applied_tick\":1000",
                                "\"config_hash\":\"" + cfg->hash + "\"",
                                "\"gains\":{"}) {
    EXPECT_NE(s.find(field), std::string::npos) << field << " in " << s;
  }
  EXPECT_EQ(s.find("\"note\""), std::string::npos) << "a tick has run";
  // The order `armctl status` has always shown: ok first, settle_s then the stream last.
  EXPECT_EQ(s.rfind("{\"ok\":true,\"state\":", 0), 0u) << s;
  EXPECT_NE(s.find("\"settle_s\":2"), std::string::npos) << s;
}

// What a scope draws: the voltage limits, the latency in coarse bins, and the stream's
// subscribers with their counts.
TEST(DaemonStatus, GivesTheLimitsTheLatencyBinsAndTheSubscribers) {
  const auto cfg = test::shipped_sim_config();
  ASSERT_TRUE(cfg);
  StatusView v = running_status_view(*cfg);
  v.wake_latency_bins[0] = 5;
  v.wake_latency_bins.back() = 2;
  v.stream.subscribers.push_back({4321, 1000, 250.0, 3, 90, 10});
  v.stream.subscriptions = 4;
  v.stream.closed_slow = 1;
  v.stream.frames_sent = 900;
  v.stream.frames_dropped = 11;
  v.stream_feed_dropped = 6;
  const std::string s = status_json(v);
  for (const std::string& field : std::vector<std::string>{
           "\"u_max_V\":[10.0,10.0]",
           "\"wake_latency_histogram\":{\"edges_us\":[2,5,10,20,50,100,200,500,1000,2000,5000,"
           "10000],\"counts\":[5,0,0,0,0,0,0,0,0,0,0,0,2]}",
           "\"stream\":{\"subscribers\":[{\"pid\":4321,\"uid\":1000,\"rate_hz\":250.0,"
           "\"columns\":3,\"frames_sent\":90,\"frames_dropped\":10}],\"subscriptions\":4,"
           "\"closed_slow\":1,\"evicted\":0,\"frames_sent\":900,\"frames_dropped\":11,\"feed_"
           "dropped\":6}"}) {
    EXPECT_NE(s.find(field), std::string::npos) << field << " in " << s;
  }
}

TEST(DaemonStatus, BeforeAnyTickAndWithoutCountersSaysSo) {
  const auto cfg = test::shipped_sim_config();
  ASSERT_TRUE(cfg);
  StatusView v = running_status_view(*cfg);
  v.state = LoopState::kReady;
  v.have_record = false;
  v.loop_allocations.reset();
  v.loop_page_faults.reset();
  v.cpus.loop_cpu = -1;
  const std::string s = status_json(v);
  EXPECT_NE(s.find("\"tick\":0,"), std::string::npos) << s;
  EXPECT_NE(s.find("\"loop_allocations\":null"), std::string::npos) << s;
  EXPECT_NE(s.find("\"loop_page_faults\":null"), std::string::npos) << s;
  EXPECT_NE(s.find("\"loop_cpu\":null"), std::string::npos) << s;
  EXPECT_NE(s.find("\"note\":\"no tick has run yet\""), std::string::npos) << s;
}

TEST(DaemonStatus, GainsAreTheControllersInForce) {
  const auto cfg = test::shipped_sim_config();
  ASSERT_TRUE(cfg);
  Config c = *cfg;
  c.controller.synthetic_velocity.ki << 12.5, 4.0;
  const std::string sv = gains_json(c.controller);
  EXPECT_NE(sv.find("\"Ki\":[12.5,4.0]"), std::string::npos) << sv;
  c.controller.type = ControllerKind::kInverseDynamics;
  const std::string id = gains_json(c.controller);
  EXPECT_NE(id.find("\"Kv\""), std::string::npos) << id;
  EXPECT_EQ(id.find("\"Ki\""), std::string::npos) << id;
}

}  // namespace daemon_status_test
}  // namespace armctl
