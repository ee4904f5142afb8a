// The live telemetry stream (daemon/stream_server.h): what a subscription gets, the frames' and
// events' JSON, and the stream thread against real sockets: decimation, events at their tick,
// a subscriber that does not read losing frames (counted) while the feed is drained and the
// others are served, hang-ups, the subscriber limit and the end line at stop.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "daemon/stream_server.h"
#include "runtime/telemetry_columns.h"

namespace armctl {
namespace stream_server_test {

using nlohmann::json;

constexpr double kPeriod = 0.001;

Request subscribe(const std::vector<std::string>& names = {}, double rate_hz = 100.0) {
  Request r;
  r.command = RequestCommand::kSubscribe;
  r.rate_hz = rate_hz;
  for (const std::string& n : names) {
    for (std::size_t i = 0; i < kTelemetryColumnCount; ++i) {
      if (kTelemetryColumns[i].name == n) r.columns.push_back(i);
    }
  }
  return r;
}

TickRecord record(std::uint64_t tick, LoopState state = LoopState::kRunning) {
  TickRecord r;
  r.tick = tick;
  r.state = state;
  r.y = {0.15 + 1e-6 * static_cast<double>(tick), 0.1};
  r.ec_m = 1e-4;
  r.ec_true_m = NAN;
  return r;
}

TEST(StreamPlan, TheRateBecomesADecimationOfTheLoopsRate) {
  Subscription s;
  ASSERT_EQ(plan_subscription(subscribe({"y1"}, 300.0), kPeriod, s), std::nullopt);
  EXPECT_EQ(s.decimation, 3u);  // 1000 / 300 rounded
  EXPECT_NEAR(s.rate_hz, 1000.0 / 3.0, 1e-9);
  ASSERT_EQ(plan_subscription(subscribe({}, 1000.0), kPeriod, s), std::nullopt);
  EXPECT_EQ(s.decimation, 1u);
  EXPECT_EQ(s.columns.size(), kTelemetryColumnCount) << "no columns named: all of them";
  ASSERT_EQ(plan_subscription(subscribe({}, 0.5), kPeriod, s), std::nullopt);
  EXPECT_EQ(s.decimation, 2000u);
  EXPECT_EQ(plan_subscription(subscribe({}, 1001.0), kPeriod, s),
            "field 'rate_hz': at most 1000 Hz (the loop's rate, 1/loop.period_s)");
  const json reply = json::parse(subscribe_reply(s, kPeriod));
  EXPECT_EQ(reply["ok"], true);
  EXPECT_EQ(reply["decimation"], 2000);
  EXPECT_EQ(reply["columns"].size(), kTelemetryColumnCount);
}

TEST(StreamPlan, ARateBelowOneFramePer100SecondsIsRefusedNotOverflowed) {
  Subscription s;
  // 1e-17 Hz at 1 kHz would be a decimation of 1e20 ticks, past any 64-bit integer.
  EXPECT_EQ(plan_subscription(subscribe({}, 1e-17), kPeriod, s),
            "field 'rate_hz': at least 0.01 Hz (a frame every 100 s), got 1e-17");
  EXPECT_EQ(plan_subscription(subscribe({}, 0.0099), kPeriod, s),
            "field 'rate_hz': at least 0.01 Hz (a frame every 100 s), got 0.0099");
  ASSERT_EQ(plan_subscription(subscribe({}, 0.01), kPeriod, s), std::nullopt);
  EXPECT_EQ(s.decimation, 100000u);
  EXPECT_NEAR(s.rate_hz, 0.01, 1e-12);
}

TEST(StreamLines, AFrameHoldsTheColumnsAsTheCsvMeansThem) {
  TickRecord r = record(1234);
  r.fault = FaultCode::kJointLimit;
  const json f = json::parse(
      frame_line(r, subscribe({"ec_true", "state", "y1", "fault"}).columns, kPeriod, 7));
  EXPECT_EQ(f["type"], "frame");
  EXPECT_DOUBLE_EQ(f["time_s"].get<double>(), 1.234);
  EXPECT_EQ(f["tick"], 1234);
  EXPECT_EQ(f["dropped"], 7);
  EXPECT_TRUE(f["ec_true"].is_null()) << "not finite: null, never 'nan' (invalid JSON)";
  EXPECT_EQ(f["state"], "Running");
  EXPECT_DOUBLE_EQ(f["y1"].get<double>(), r.y[0]);
  EXPECT_EQ(f["fault"], static_cast<int>(FaultCode::kJointLimit));
  // The line keeps the request's order (the parsed json above sorts its keys).
  const std::string line = frame_line(r, subscribe({"y1", "ec"}).columns, kPeriod, 0);
  EXPECT_LT(line.find("\"y1\""), line.find("\"ec\"")) << line;

  const LoopState from = LoopState::kRunning;
  TickRecord s = record(99, LoopState::kFault);
  s.fault = FaultCode::kWorkspace;
  const json e = json::parse(state_line(s, &from, kPeriod));
  EXPECT_EQ(e["type"], "state");
  EXPECT_EQ(e["from"], "Running");
  EXPECT_EQ(e["to"], "Fault");
  EXPECT_EQ(e["fault"], to_string(FaultCode::kWorkspace));
  EXPECT_TRUE(json::parse(state_line(s, nullptr, kPeriod))["from"].is_null());
  s.config_version = 3;
  EXPECT_EQ(json::parse(reload_line(s, kPeriod))["config_version"], 3);
}

class StreamServerTest : public ::testing::Test {
 protected:
  void TearDown() override {
    for (const int fd : clients_) close(fd);
  }
  // A connected pair: the client's end, and the server's end handed to add().
  std::pair<int, int> connection() {
    int sv[2];
    EXPECT_EQ(socketpair(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0, sv), 0);
    clients_.push_back(sv[0]);
    return {sv[0], sv[1]};
  }
  // Lines the client has received so far, appended to lines.
  static void read_lines(int fd, std::string& partial, std::vector<json>& lines) {
    char buf[65536];
    for (ssize_t n; (n = recv(fd, buf, sizeof buf, MSG_DONTWAIT)) > 0;) {
      partial.append(buf, static_cast<std::size_t>(n));
    }
    for (std::size_t nl; (nl = partial.find('\n')) != std::string::npos;) {
      lines.push_back(json::parse(partial.substr(0, nl)));
      partial.erase(0, nl + 1);
    }
  }
  template <typename Done>
  static bool wait_until(Done done, std::chrono::milliseconds limit = std::chrono::seconds(30)) {
    const auto until = std::chrono::steady_clock::now() + limit;
    while (!done()) {
      if (std::chrono::steady_clock::now() > until) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return true;
  }

  SpscRing<TickRecord> feed_{1u << 14};
  std::vector<int> clients_;
};

TEST_F(StreamServerTest, FramesAtTheRateAndEventsAtTheirTick) {
  StreamServer server(feed_, kPeriod);
  server.start();
  EXPECT_FALSE(server.wanted().load());
  const std::pair<int, int> client_pair = connection();
  const int client = client_pair.first, end = client_pair.second;
  ASSERT_EQ(server.add(end, {42, 1000, 1000}, subscribe({"y1", "state"}, 250.0), "earlier\n"),
            std::nullopt);
  EXPECT_TRUE(server.wanted().load()) << "the writer feeds the tap once someone watches";
  for (std::uint64_t t = 1; t <= 40; ++t) {
    TickRecord r = record(t, t < 19 ? LoopState::kRunning : LoopState::kStopping);
    r.config_applied = t == 10;
    r.config_version = t >= 10 ? 2 : 1;
    ASSERT_TRUE(feed_.push(r));
  }
  std::string partial, earlier;
  std::vector<json> lines;
  // The replies the control server had not sent come first, as they were.
  ASSERT_TRUE(wait_until([&] {
    char buf[8];
    const ssize_t n = recv(client, buf, 8, MSG_DONTWAIT | MSG_PEEK);
    if (n == 8) earlier.assign(buf, 8);
    return n == 8;
  }));
  EXPECT_EQ(earlier, "earlier\n");
  ASSERT_EQ(recv(client, &earlier[0], 8, MSG_DONTWAIT), 8);
  ASSERT_TRUE(wait_until([&] {
    read_lines(client, partial, lines);
    return !lines.empty() && lines.back().value("tick", 0) == 40;
  }));
  ASSERT_GE(lines.size(), 1u);
  EXPECT_EQ(lines[0]["ok"], true);
  EXPECT_EQ(lines[0]["decimation"], 4);
  std::vector<std::uint64_t> frame_ticks;
  std::vector<std::string> events;
  for (const json& l : lines) {
    if (l.value("type", "") == "frame") frame_ticks.push_back(l["tick"]);
    if (l.value("type", "") == "state" || l.value("type", "") == "reload") {
      events.push_back(l["type"].get<std::string>() + "@" + std::to_string(l["tick"].get<int>()));
    }
  }
  EXPECT_EQ(frame_ticks, (std::vector<std::uint64_t>{4, 8, 12, 16, 20, 24, 28, 32, 36, 40}));
  // The first record announces the state; a change and a reload at their own ticks, which no
  // frame falls on.
  EXPECT_EQ(events, (std::vector<std::string>{"state@1", "reload@10", "state@19"}));
  server.stop("the test is over");
  read_lines(client, partial, lines);
  EXPECT_EQ(lines.back()["type"], "end");
  EXPECT_EQ(lines.back()["reason"], "the test is over");
}

TEST_F(StreamServerTest, ASubscriberThatDoesNotReadLosesFramesAndHoldsUpNothing) {
  StreamLimits limits;
  limits.max_pending_output = 64u << 10;
  // A loaded machine can make this test slow; the slow subscriber must not be closed meanwhile.
  limits.stalled_timeout = std::chrono::milliseconds(120000);
  StreamServer server(feed_, kPeriod, limits);
  server.start();
  const std::pair<int, int> slow_pair = connection();
  const int slow = slow_pair.first, slow_end = slow_pair.second;
  const std::pair<int, int> fast_pair = connection();
  const int fast = fast_pair.first, fast_end = fast_pair.second;
  ASSERT_EQ(server.add(slow_end, {1, 0, 0}, subscribe({}, 1000.0), ""), std::nullopt);
  ASSERT_EQ(server.add(fast_end, {2, 0, 0}, subscribe({"y1"}, 1000.0), ""), std::nullopt);
  std::string partial;
  std::vector<json> lines;
  // 20000 ticks of every column (some 14 MB) that the slow one never reads. The feed is kept
  // at most kAhead records ahead of the stream thread, and the fast one is read every 32: its
  // unread output stays under (kAhead + 32) short frames, a few KB against its 64 KB allowance,
  // however the machine schedules the two threads. (Filled to capacity, a stream thread that
  // is descheduled under load catches up in one burst of thousands of frames, and the fast one
  // loses hundreds of them.)
  constexpr std::size_t kAhead = 256;
  std::uint64_t t = 0;
  while (t < 20000) {
    if (feed_.size() < kAhead && feed_.push(record(t + 1))) {
      ++t;
    } else {
      std::this_thread::sleep_for(
          std::chrono::milliseconds(1));  // the stream thread is draining the feed
    }
    if (t % 32 == 0) read_lines(fast, partial, lines);
  }
  ASSERT_TRUE(wait_until([&] {
    read_lines(fast, partial, lines);
    return !lines.empty() && lines.back().value("tick", 0) == 20000;
  })) << "the fast subscriber gets its frames while the slow one is stuck";
  ASSERT_TRUE(wait_until([&] { return feed_.size() == 0; })) << "the feed is drained";
  // The stats are published after each batch is sent: the snapshot that counts all 20000
  // records for both may come a moment after the fast one has read its last frame.
  StreamStats stats;
  ASSERT_TRUE(wait_until([&] {
    stats = server.stats();
    return stats.subscribers.size() == 2 &&
           stats.subscribers[0].frames_sent + stats.subscribers[0].frames_dropped == 20000u &&
           stats.subscribers[1].frames_sent + stats.subscribers[1].frames_dropped == 20000u;
  })) << "every record counted for both";
  ASSERT_EQ(stats.subscribers.size(), 2u);
  EXPECT_GT(stats.subscribers[0].frames_dropped, 0u) << "the slow one lost frames";
  EXPECT_EQ(stats.subscribers[0].frames_sent + stats.subscribers[0].frames_dropped, 20000u);
  EXPECT_EQ(stats.subscribers[1].frames_dropped, 0u);
  EXPECT_EQ(stats.subscribers[1].frames_sent, 20000u);
  // Once it reads, its later frames say how many it lost before each.
  std::string slow_partial;
  std::vector<json> slow_lines;
  EXPECT_TRUE(wait_until([&] {
    (void)feed_.push(record(++t));
    slow_lines.clear();
    read_lines(slow, slow_partial, slow_lines);
    for (const json& l : slow_lines) {
      if (l.value("type", "") == "frame" && l["dropped"].get<std::uint64_t>() > 0) return true;
    }
    return false;
  }));
}

TEST_F(StreamServerTest, ASubscriberThatTakesNothingForTheTimeoutIsClosed) {
  StreamLimits limits;
  limits.max_pending_output = 8u << 10;
  limits.stalled_timeout = std::chrono::milliseconds(100);
  StreamServer server(feed_, kPeriod, limits);
  server.start();
  const std::pair<int, int> slow_pair = connection();
  const int slow = slow_pair.first, slow_end = slow_pair.second;
  ASSERT_EQ(server.add(slow_end, {1, 0, 0}, subscribe({}, 1000.0), ""), std::nullopt);
  std::uint64_t t = 0;
  ASSERT_TRUE(wait_until([&] {
    for (int k = 0; k < 100; ++k) (void)feed_.push(record(++t));
    return server.stats().closed_slow == 1;
  }));
  EXPECT_TRUE(server.stats().subscribers.empty());
  EXPECT_FALSE(server.wanted().load()) << "nobody left: the writer stops feeding the tap";
}

TEST_F(StreamServerTest, AHangUpEndsTheSubscriptionAndTheLimitHolds) {
  StreamLimits limits;
  limits.max_subscribers = 2;
  StreamServer server(feed_, kPeriod, limits);
  server.start();
  const std::pair<int, int> a_pair = connection();
  const int a = a_pair.first, a_end = a_pair.second;
  const std::pair<int, int> b_pair = connection();
  const int b = b_pair.first, b_end = b_pair.second;
  const std::pair<int, int> c_pair = connection();
  const int c = c_pair.first, c_end = c_pair.second;
  ASSERT_EQ(server.add(a_end, {1, 0, 0}, subscribe(), ""), std::nullopt);
  ASSERT_EQ(server.add(b_end, {2, 0, 0}, subscribe(), ""), std::nullopt);
  EXPECT_EQ(server.add(c_end, {3, 0, 0}, subscribe(), ""),
            "too many subscribers (2); try again when one has gone");
  close(c_end);  // refused: still the caller's
  close(a);
  clients_.erase(clients_.begin());
  // b alone in the stats, not merely one subscriber: a snapshot published after a was taken
  // in and before b was shows one too, with a's hang-up not yet seen (likeliest on a slow build
  // such as ASan's).
  ASSERT_TRUE(wait_until([&] {
    (void)feed_.push(record(1));
    const StreamStats st = server.stats();
    return st.subscribers.size() == 1 && st.subscribers[0].pid == 2;
  }));
  const std::pair<int, int> d_pair = connection();
  const int d = d_pair.first, d_end = d_pair.second;
  EXPECT_EQ(server.add(d_end, {}, subscribe(), ""), std::nullopt) << "the hung-up one made room";
  server.stop("bye");
  EXPECT_FALSE(server.wanted().load());
}

TEST_F(StreamServerTest, WhenFullTheSubscriberFurthestBehindMakesRoom) {
  StreamLimits limits;
  limits.max_subscribers = 2;
  limits.max_pending_output = 4096;
  limits.event_reserve = 1024;
  limits.stalled_timeout = std::chrono::hours(1);  // only the eviction can make room here
  StreamServer server(feed_, kPeriod, limits);
  server.start();
  const std::pair<int, int> slow_pair = connection();
  const std::pair<int, int> fast_pair = connection();
  const std::pair<int, int> new_pair = connection();
  // A small socket buffer: the slow one is behind after a few frames, not a few hundred.
  const int small = 4096;
  ASSERT_EQ(setsockopt(slow_pair.second, SOL_SOCKET, SO_SNDBUF, &small, sizeof small), 0);
  ASSERT_EQ(server.add(slow_pair.second, {1, 0, 0}, subscribe({}, 1000.0), ""), std::nullopt);
  ASSERT_EQ(server.add(fast_pair.second, {2, 0, 0}, subscribe({"y1"}, 1000.0), ""), std::nullopt);
  std::string partial;
  std::vector<json> lines;
  std::uint64_t tick = 1;
  // The slow one never reads: its socket fills and it loses frames; the fast one reads all.
  // While it is not yet behind, the new one is refused (the caller keeps its descriptor).
  ASSERT_TRUE(wait_until([&] {
    for (int i = 0; i < 10; ++i) (void)feed_.push(record(tick++));
    read_lines(fast_pair.first, partial, lines);
    return server.add(new_pair.second, {3, 0, 0}, subscribe({"y1"}, 100.0), "") == std::nullopt;
  })) << "a slow subscriber kept a new one out";
  ASSERT_TRUE(wait_until([&] {
    (void)feed_.push(record(tick++));
    read_lines(fast_pair.first, partial, lines);
    const StreamStats st = server.stats();
    return st.subscribers.size() == 2 && st.subscribers[0].pid == 2 && st.subscribers[1].pid == 3;
  })) << "the slow one was not the one closed";
  // The slow one's connection is closed: its reads come to the end.
  char buf[65536];
  ASSERT_TRUE(
      wait_until([&] { return recv(slow_pair.first, buf, sizeof buf, MSG_DONTWAIT) == 0; }));
  server.stop("bye");
}

}  // namespace stream_server_test
}  // namespace armctl
