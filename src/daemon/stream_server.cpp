#include "daemon/stream_server.h"

#include <poll.h>
#include <pthread.h>
#include <sys/socket.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <type_traits>

#include "base/json.h"
#include "runtime/telemetry_columns.h"

namespace armctl {

namespace {

// A column's value as JSON: a number, the state's name, or null for what is not finite (the
// telemetry CSV's own conventions: a fault is its number, a flag 0 or 1).
Json column_value(const TickRecord& r, const TelemetryColumn& c) {
  return visit_field(c.field, [&](auto field) -> Json {
    const auto v = printf_value(r, field);
    using Value = std::decay_t<decltype(v)>;
    if constexpr (std::is_same_v<Value, const char*>) {
      return std::string(v);
    } else if constexpr (std::is_floating_point_v<Value>) {
      return std::isfinite(v) ? Json(v) : Json(nullptr);
    } else {
      return Json(v);
    }
  });
}

double loop_time_s(const TickRecord& r, double period_s) {
  return static_cast<double>(r.tick) * period_s;
}

}  // namespace

std::optional<std::string> plan_subscription(const Request& r, double period_s, Subscription& out) {
  const double loop_hz = 1.0 / period_s;
  if (r.rate_hz > loop_hz * (1.0 + 1e-9)) {
    char rate[32];
    std::snprintf(rate, sizeof rate, "%g", loop_hz);
    return std::string("field 'rate_hz': at most ") + rate +
           " Hz (the loop's rate, 1/loop.period_s)";
  }
  if (!(r.rate_hz >= kMinStreamRateHz)) {
    char msg[96];
    std::snprintf(msg, sizeof msg, "field 'rate_hz': at least %g Hz (a frame every %g s), got %g",
                  kMinStreamRateHz, 1.0 / kMinStreamRateHz, r.rate_hz);
    return std::string(msg);
  }
  out = {};
  if (r.columns.empty()) {
    for (std::size_t i = 0; i < kTelemetryColumnCount; ++i) out.columns.push_back(i);
  } else {
    out.columns = r.columns;
  }
  out.decimation = std::max<std::uint64_t>(1, std::llround(loop_hz / r.rate_hz));
  out.rate_hz = loop_hz / static_cast<double>(out.decimation);
  return std::nullopt;
}

std::string subscribe_reply(const Subscription& s, double period_s) {
  Json names = Json::array();
  for (const std::size_t c : s.columns) names.push_back(kTelemetryColumns[c].name);
  return json_text(Json{{"ok", true},
                        {"command", "subscribe"},
                        {"columns", names},
                        {"rate_hz", s.rate_hz},
                        {"decimation", s.decimation},
                        {"period_s", period_s}});
}

std::string frame_line(const TickRecord& r, const std::vector<std::size_t>& columns,
                       double period_s, std::uint64_t dropped) {
  Json f{{"type", "frame"},
         {"time_s", loop_time_s(r, period_s)},
         {"tick", r.tick},
         {"dropped", dropped}};
  for (const std::size_t c : columns) {
    f[std::string(kTelemetryColumns[c].name)] = column_value(r, kTelemetryColumns[c]);
  }
  return json_text(f);
}

std::string state_line(const TickRecord& r, const LoopState* from, double period_s) {
  return json_text(Json{{"type", "state"},
                        {"time_s", loop_time_s(r, period_s)},
                        {"tick", r.tick},
                        {"from", from ? Json(to_string(*from)) : Json(nullptr)},
                        {"to", to_string(r.state)},
                        {"fault", to_string(r.fault)},
                        {"warning", to_string(r.warning)}});
}

std::string reload_line(const TickRecord& r, double period_s) {
  return json_text(Json{{"type", "reload"},
                        {"time_s", loop_time_s(r, period_s)},
                        {"tick", r.tick},
                        {"config_version", r.config_version}});
}

StreamServer::StreamServer(SpscRing<TickRecord>& feed, double period_s, const StreamLimits& limits)
    : feed_(feed), period_s_(period_s), limits_(limits) {}

StreamServer::~StreamServer() { stop("the daemon is stopping"); }

void StreamServer::start() {
  thread_ = std::thread([this] {
    pthread_setname_np(pthread_self(), "armctl-stream");
    body();
  });
}

void StreamServer::stop(const std::string& reason) {
  if (thread_.joinable()) {
    stop_.store(true, std::memory_order_release);
    thread_.join();
  }
  take_new();
  while (feed_records(limits_.batch_records)) {  // what the writer's last drain left
  }
  for (Subscriber& s : subscribers_) {
    close_subscriber(s, reason);
    gone_sent_ += s.sent;
    gone_dropped_ += s.dropped;
  }
  subscribers_.clear();
  wanted_.store(false, std::memory_order_release);
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    count_ = 0;
  }
  publish_stats();
}

std::optional<std::string> StreamServer::add(int fd, const PeerCredentials& peer, const Request& r,
                                             std::string pending_output) {
  Subscriber s;
  if (auto refusal = plan_subscription(r, period_s_, s.plan)) return refusal;
  const std::lock_guard<std::mutex> lock(mutex_);
  if (count_ - evict_.size() >= limits_.max_subscribers) {
    if (behind_ == 0) {
      return "too many subscribers (" + std::to_string(limits_.max_subscribers) +
             "); try again when one has gone";
    }
    evict_.push_back(behind_);  // counted until the stream thread has closed it
    behind_ = 0;
  }
  s.id = next_id_++;
  s.peer = peer;
  s.out = std::move(pending_output);
  s.out += subscribe_reply(s.plan, period_s_) + "\n";
  s.output_since = std::chrono::steady_clock::now();
  s.fd.reset(fd);
  incoming_.push_back(std::move(s));
  ++count_;
  ++stats_.subscriptions;
  wanted_.store(true, std::memory_order_release);
  return std::nullopt;
}

StreamStats StreamServer::stats() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

void StreamServer::body() {
  while (!stop_.load(std::memory_order_acquire)) {
    take_new();
    const bool more = feed_records(limits_.batch_records);
    poll_subscribers(more ? std::chrono::milliseconds(0) : limits_.poll_interval);
    publish_stats();
  }
}

void StreamServer::take_new() {
  const std::lock_guard<std::mutex> lock(mutex_);
  evict_chosen();
  for (Subscriber& s : incoming_) subscribers_.push_back(std::move(s));
  incoming_.clear();
}

void StreamServer::evict_chosen() {
  if (evict_.empty()) return;
  const std::size_t before = subscribers_.size();
  std::erase_if(subscribers_, [this](Subscriber& s) {
    if (std::find(evict_.begin(), evict_.end(), s.id) == evict_.end()) return false;
    close_subscriber(s, "the stream is full (" + std::to_string(limits_.max_subscribers) +
                            " subscribers) and this one was the furthest behind: closed to "
                            "make room for a new one");
    gone_sent_ += s.sent;
    gone_dropped_ += s.dropped;
    ++evicted_;
    return true;
  });
  // One already gone by itself was counted out when it was erased.
  count_ -= before - subscribers_.size();
  evict_.clear();
}

std::uint64_t StreamServer::furthest_behind() const {
  const Subscriber* worst = nullptr;
  for (const Subscriber& s : subscribers_) {
    if (!s.fd.valid() || s.out.empty() || s.dropped == 0) continue;
    if (worst == nullptr || s.dropped > worst->dropped) worst = &s;
  }
  return worst != nullptr ? worst->id : 0;
}

bool StreamServer::append(Subscriber& s, const std::string& line, std::size_t limit) {
  if (s.out.size() + line.size() + 1 > limit) return false;
  if (s.out.empty()) s.output_since = std::chrono::steady_clock::now();
  s.out += line;
  s.out += '\n';
  return true;
}

bool StreamServer::feed_records(std::size_t max) {
  const std::size_t event_limit = limits_.max_pending_output + limits_.event_reserve;
  struct SharedFrame {
    const std::vector<std::size_t>* columns;
    std::uint64_t dropped;
    std::string text;
  };
  // One frame's text per tick for each distinct column list and drop count: ten scopes that
  // watch the same columns and keep up cost one formatting.
  std::vector<SharedFrame> frames;
  TickRecord r;
  for (std::size_t n = 0; n < max; ++n) {
    if (!feed_.pop(r)) return false;
    const bool state_changed = have_state_ && r.state != last_state_;
    const LoopState previous = last_state_;
    last_state_ = r.state;
    have_state_ = true;
    frames.clear();
    for (Subscriber& s : subscribers_) {
      if (!s.seen_a_record || state_changed) {
        (void)append(s, state_line(r, s.seen_a_record ? &previous : nullptr, period_s_),
                     event_limit);
        s.seen_a_record = true;
      }
      if (r.config_applied) (void)append(s, reload_line(r, period_s_), event_limit);
      if (r.tick % s.plan.decimation != 0) continue;
      auto shared = std::find_if(frames.begin(), frames.end(), [&](const SharedFrame& f) {
        return *f.columns == s.plan.columns && f.dropped == s.dropped;
      });
      if (shared == frames.end()) {
        frames.push_back(
            {&s.plan.columns, s.dropped, frame_line(r, s.plan.columns, period_s_, s.dropped)});
        shared = frames.end() - 1;
      }
      if (append(s, shared->text, limits_.max_pending_output)) {
        ++s.sent;
      } else {
        ++s.dropped;
      }
    }
  }
  return feed_.size() > 0;
}

void StreamServer::send_to(Subscriber& s, std::chrono::steady_clock::time_point now) {
  while (!s.out.empty()) {
    const ssize_t n = send(s.fd.get(), s.out.data(), s.out.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n > 0) {
      s.out.erase(0, static_cast<std::size_t>(n));
      s.output_since = now;
      continue;
    }
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) break;
    if (n < 0 && errno == EINTR) continue;
    s.fd.reset();  // the connection broke
    return;
  }
  if (!s.out.empty() && now - s.output_since > limits_.stalled_timeout) {
    close_subscriber(s, "this subscriber took nothing for " +
                            std::to_string(limits_.stalled_timeout.count()) + " ms");
    ++closed_slow_;
  }
}

void StreamServer::poll_subscribers(std::chrono::milliseconds timeout) {
  std::vector<pollfd> fds;
  fds.reserve(subscribers_.size());
  for (const Subscriber& s : subscribers_) {
    fds.push_back({s.fd.get(), static_cast<short>(POLLIN | (s.out.empty() ? 0 : POLLOUT)), 0});
  }
  (void)poll(fds.data(), fds.size(), static_cast<int>(timeout.count()));
  const auto now = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < subscribers_.size(); ++i) {
    Subscriber& s = subscribers_[i];
    if (fds[i].revents & POLLIN) {
      // What a subscriber sends means nothing; it is read only to see it hang up.
      char sink[4096];
      for (int reads = 0; reads < 4; ++reads) {
        const ssize_t n = recv(s.fd.get(), sink, sizeof sink, MSG_DONTWAIT);
        if (n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)) {
          s.fd.reset();
          break;
        }
        if (n < 0) break;
      }
    }
    if (s.fd.valid() && (fds[i].revents & (POLLERR | POLLNVAL))) s.fd.reset();
    if (s.fd.valid()) send_to(s, now);
  }
  const std::size_t before = subscribers_.size();
  std::erase_if(subscribers_, [this](const Subscriber& s) {
    if (s.fd.valid()) return false;
    gone_sent_ += s.sent;
    gone_dropped_ += s.dropped;
    return true;
  });
  if (subscribers_.size() != before) {
    const std::lock_guard<std::mutex> lock(mutex_);
    count_ -= before - subscribers_.size();
    if (count_ == 0) wanted_.store(false, std::memory_order_release);
  }
}

void StreamServer::close_subscriber(Subscriber& s, const std::string& end_reason) {
  if (!s.fd.valid()) return;
  const std::string end = json_text(Json{{"type", "end"}, {"reason", end_reason}}) + "\n";
  // The end line goes after what is pending, if it fits in the socket now; never waited for.
  if (send(s.fd.get(), s.out.data(), s.out.size(), MSG_NOSIGNAL | MSG_DONTWAIT) ==
      static_cast<ssize_t>(s.out.size())) {
    (void)send(s.fd.get(), end.data(), end.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
  }
  s.out.clear();
  s.fd.reset();
}

void StreamServer::publish_stats() {
  const std::lock_guard<std::mutex> lock(mutex_);
  stats_.subscribers.clear();
  stats_.frames_sent = gone_sent_;
  stats_.frames_dropped = gone_dropped_;
  // Published with the list it is gone from, so that a reader never sees it in both.
  stats_.closed_slow = closed_slow_;
  stats_.evicted = evicted_;
  behind_ = furthest_behind();
  for (const Subscriber& s : subscribers_) {
    stats_.frames_sent += s.sent;
    stats_.frames_dropped += s.dropped;
    if (!s.fd.valid()) continue;
    stats_.subscribers.push_back(
        {s.peer.pid, s.peer.uid, s.plan.rate_hz, s.plan.columns.size(), s.sent, s.dropped});
  }
}

}  // namespace armctl
