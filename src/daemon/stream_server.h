// The live telemetry stream (docs/live-scope.md): control connections that subscribed, served on
// a thread of their own ("armctl-stream", on the housekeeping CPUs like every thread but the
// loop). It is fed by the telemetry writer's tap, never by the loop: the loop's work does not
// depend on how many watch. Every write is non-blocking and every buffer bounded: a subscriber
// that reads too slowly loses frames (counted, in its stream and in status) and, after
// `stalled_timeout` without taking anything, is closed; it never holds up the loop, the
// telemetry file, the control socket or another subscriber.
#pragma once

#include <sys/types.h>

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "base/unique_fd.h"
#include "daemon/control_server.h"
#include "protocol/protocol.h"
#include "runtime/spsc_ring.h"
#include "runtime/tick_record.h"

namespace armctl {

struct StreamLimits {
  std::size_t max_subscribers = 16;
  std::size_t max_pending_output = 256u << 10;  // bytes of frames a subscriber has not read
  std::size_t event_reserve = 16u << 10;        // room past that kept for state/reload events
  std::chrono::milliseconds stalled_timeout{10000};
  std::chrono::milliseconds poll_interval{10};  // how often the feed is looked at
  // Records formatted between two sends: a burst (the writer after a stall) goes out in
  // pieces, not all into the buffers first.
  std::size_t batch_records = 64;
};

// One subscriber, as status shows it.
struct SubscriberStats {
  pid_t pid = 0;
  uid_t uid = 0;
  double rate_hz = 0.0;
  std::size_t columns = 0;
  std::uint64_t frames_sent = 0;  // put into its connection's buffer
  std::uint64_t frames_dropped = 0;
};

struct StreamStats {
  std::vector<SubscriberStats> subscribers;
  std::uint64_t subscriptions = 0;  // accepted since start
  std::uint64_t closed_slow = 0;    // closed for taking nothing for stalled_timeout
  std::uint64_t evicted = 0;        // closed, the furthest behind, to make room for a new one
  // Frames sent and dropped over every subscription since start, the gone ones included.
  std::uint64_t frames_sent = 0, frames_dropped = 0;
};

// The slowest subscription [Hz]: a frame every 100 s. Below it the decimation, loop rate /
// rate_hz, would leave any integer (1e-17 Hz at 1 kHz is 1e20 ticks between frames).
inline constexpr double kMinStreamRateHz = 0.01;

// A subscription's answer and what it sends (pure, for the tests).
struct Subscription {
  std::vector<std::size_t> columns;  // kTelemetryColumns indices; never empty
  std::uint64_t decimation = 1;
  double rate_hz = 0.0;  // the rate it gets: the loop's rate / decimation
};
// The subscription a request asks for in out, and nullopt; or the refusal. period_s: the
// loop's period.
[[nodiscard]] std::optional<std::string> plan_subscription(const Request& r, double period_s,
                                                           Subscription& out);
[[nodiscard]] std::string subscribe_reply(const Subscription& s, double period_s);
// One frame of the subscribed columns: {"type":"frame","time_s":..,"tick":..,"dropped":..,...}.
[[nodiscard]] std::string frame_line(const TickRecord& r, const std::vector<std::size_t>& columns,
                                     double period_s, std::uint64_t dropped);
// {"type":"state",...}: from is null for a subscriber's first record.
[[nodiscard]] std::string state_line(const TickRecord& r, const LoopState* from, double period_s);
[[nodiscard]] std::string reload_line(const TickRecord& r, double period_s);

class StreamServer {
 public:
  StreamServer(SpscRing<TickRecord>& feed, double period_s, const StreamLimits& limits = {});
  ~StreamServer();
  StreamServer(const StreamServer&) = delete;
  StreamServer& operator=(const StreamServer&) = delete;

  void start();
  // Sends every subscriber {"type":"end","reason":reason}, closes them, joins the thread.
  void stop(const std::string& reason);

  // From the supervisor, for a subscribe request on connection fd (non-blocking), whose
  // unread replies so far are pending_output: nullopt and the connection is the stream's from
  // now on, or the refusal (the caller keeps fd). When every slot is taken, the subscriber furthest
  // behind (frames dropped, output waiting) is closed to make room, as the control socket drops
  // the client quiet the longest: slow subscribers cannot keep a scope out. Only when every
  // subscriber keeps up is the new one refused.
  [[nodiscard]] std::optional<std::string> add(int fd, const PeerCredentials& peer,
                                               const Request& r, std::string pending_output);
  // True while anyone is subscribed: the telemetry writer feeds the tap only then.
  [[nodiscard]] const std::atomic<bool>& wanted() const noexcept { return wanted_; }
  [[nodiscard]] StreamStats stats() const;

 private:
  struct Subscriber {
    std::uint64_t id = 0;
    UniqueFd fd;
    PeerCredentials peer;
    Subscription plan;
    std::string out;
    std::uint64_t sent = 0, dropped = 0;
    bool seen_a_record = false;
    std::chrono::steady_clock::time_point output_since;  // pending output last moved
  };

  void body();
  void take_new();
  // Up to max records from the feed into the subscribers' buffers; true if more are waiting.
  bool feed_records(std::size_t max);
  void send_to(Subscriber& s, std::chrono::steady_clock::time_point now);
  void poll_subscribers(std::chrono::milliseconds timeout);
  void close_subscriber(Subscriber& s, const std::string& end_reason);
  void publish_stats();
  // The subscriber to close for a new one: the most frames dropped of those with output
  // waiting (0: none is behind). Under mutex_.
  [[nodiscard]] std::uint64_t furthest_behind() const;
  // Closes the subscribers add() chose to make room; under mutex_.
  void evict_chosen();
  // Appends line to s's output if it fits within limit; false if it did not.
  static bool append(Subscriber& s, const std::string& line, std::size_t limit);

  SpscRing<TickRecord>& feed_;
  double period_s_;
  StreamLimits limits_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> wanted_{false};
  LoopState last_state_ = LoopState::kReady;
  bool have_state_ = false;
  std::vector<Subscriber> subscribers_;             // the stream thread's own
  std::uint64_t gone_sent_ = 0, gone_dropped_ = 0;  // of the subscribers closed so far
  std::uint64_t closed_slow_ = 0;

  std::uint64_t evicted_ = 0;

  mutable std::mutex mutex_;  // guards the members below (supervisor and stream thread)
  std::vector<Subscriber> incoming_;
  StreamStats stats_;
  std::size_t count_ = 0;  // subscribers, incoming included
  std::uint64_t next_id_ = 1;
  std::uint64_t behind_ = 0;          // furthest_behind() as last published
  std::vector<std::uint64_t> evict_;  // chosen by add(), closed by the stream thread
};

}  // namespace armctl
