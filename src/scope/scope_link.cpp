#include "scope/scope_link.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "client/control_client.h"
#include "protocol/client_messages.h"
#include "scope/errors.h"

namespace armctl::scope {

namespace {

// How often a blocked read looks at stop() [ms].
constexpr int kStreamPollMs = 200;

// The next line from the daemon into line: true; false on a timeout. Throws when the daemon
// closed the stream (or on an error, control_client.h).
bool next_stream_line(ControlConnection& daemon, std::string& line) {
  const ControlConnection::Wait got = daemon.next_line(line, kStreamPollMs);
  if (got == ControlConnection::Wait::kClosed) {
    throw ScopeError("the daemon closed the stream");
  }
  return got == ControlConnection::Wait::kLine;
}

double number_or_nan(const Json& v) {
  return v.is_number() ? v.get<double>() : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

DaemonLink::DaemonLink(std::string socket_path, FrameBuffer& frames,
                       std::vector<std::string> columns, double rate_hz)
    : socket_path_(std::move(socket_path)),
      frames_(frames),
      columns_(std::move(columns)),
      rate_hz_(rate_hz) {
  snapshot_.stream_error = snapshot_.status_error = "not connected yet";
}

DaemonLink::~DaemonLink() { stop(); }

void DaemonLink::start() {
  stream_ = std::thread([this] { stream_thread(); });
  status_ = std::thread([this] { status_thread(); });
}

void DaemonLink::stop() {
  {
    const std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  if (stream_.joinable()) stream_.join();
  if (status_.joinable()) status_.join();
}

LinkSnapshot DaemonLink::snapshot() const {
  const std::lock_guard lock(mutex_);
  return snapshot_;
}

void DaemonLink::refresh_status() {
  {
    const std::lock_guard lock(mutex_);
    refresh_ = true;
  }
  wake_.notify_all();
}

void DaemonLink::pause(double seconds, bool wake_on_refresh) {
  std::unique_lock lock(mutex_);
  wake_.wait_for(lock, std::chrono::duration<double>(seconds),
                 [&] { return stopping_ || (wake_on_refresh && refresh_); });
  if (wake_on_refresh) refresh_ = false;
}

void DaemonLink::stream_thread() {
  // Reconnects at once after a stream that ran, with a growing pause (to 2 s) while the daemon
  // refuses or is away: a restarting daemon is back within a second or two.
  double backoff_s = 0.25;
  for (;;) {
    {
      const std::lock_guard lock(mutex_);
      if (stopping_) return;
    }
    std::string why;
    bool streamed = false;
    try {
      why = run_subscription();
      streamed = true;
    } catch (const std::exception& e) {
      why = e.what();
    }
    {
      const std::lock_guard lock(mutex_);
      snapshot_.stream_connected = false;
      snapshot_.stream_error = why;
    }
    backoff_s = streamed ? 0.25 : std::min(backoff_s * 2, 2.0);
    pause(backoff_s, false);
  }
}

std::string DaemonLink::run_subscription() {
  ControlConnection daemon(socket_path_);
  daemon.send_line(
      ClientRequest(RequestCommand::kSubscribe).columns(columns_).rate_hz(rate_hz_).line());
  std::string line;
  while (!next_stream_line(daemon, line)) {
    const std::lock_guard lock(mutex_);
    if (stopping_) return "stopped";
  }
  std::string unreadable;
  const std::optional<ControlReply> reply = read_reply(line, unreadable);
  if (!reply || !reply->ok) {
    throw ScopeError("subscribe refused: " + (reply ? reply->error : line));
  }
  stream_columns_ = reply->body.value("columns", columns_);
  frames_.begin_session(stream_columns_);
  {
    const std::lock_guard lock(mutex_);
    snapshot_.stream_connected = true;
    snapshot_.stream_error.clear();
  }
  refresh_status();  // a new stream may be a new daemon
  for (;;) {
    if (next_stream_line(daemon, line)) {
      const Json event = Json::parse(line, nullptr, false);
      // A line that is not the protocol is skipped: the next one may be.
      if (event.is_object() && event.value("type", "") == "end") {
        return "the daemon ended the stream: " + event.value("reason", std::string("?"));
      }
      if (event.is_object()) handle_stream_event(event, line);
    }
    const std::lock_guard lock(mutex_);
    if (stopping_) return "stopped";
  }
}

void DaemonLink::handle_stream_event(const Json& event, const std::string& line) {
  const std::string type = event.value("type", "");
  if (type == "frame") {
    std::vector<double> values;
    values.reserve(stream_columns_.size());
    for (const std::string& c : stream_columns_) {
      const auto v = event.find(c);
      values.push_back(v == event.end() ? std::numeric_limits<double>::quiet_NaN()
                                        : number_or_nan(*v));
    }
    frames_.push_frame(number_or_nan(event.value("time_s", Json())), std::move(values),
                       event.value("dropped", std::uint64_t{0}));
  } else if (type == "state" || type == "reload") {
    frames_.push_event(line);
    refresh_status();
  }
}

void DaemonLink::status_thread() {
  for (;;) {
    {
      const std::lock_guard lock(mutex_);
      if (stopping_) return;
    }
    poll_status_once();
    pause(1.0, true);
  }
}

void DaemonLink::poll_status_once() {
  std::string line;
  try {
    line = control_request(socket_path_, request_line(RequestCommand::kStatus), 2000);
  } catch (const std::exception& e) {
    const std::lock_guard lock(mutex_);
    snapshot_.status_connected = false;
    snapshot_.status_error = e.what();
    return;
  }
  std::string unreadable;
  std::optional<ControlReply> reply = read_reply(line, unreadable);
  if (!reply) {
    const std::lock_guard lock(mutex_);
    snapshot_.status_connected = false;
    snapshot_.status_error = "unreadable status reply: " + line.substr(0, 200);
    return;
  }
  auto status = std::make_shared<Json>(std::move(reply->body));
  // The daemon's limits.u_max_V, from its status (every daemon of this version gives it).
  std::vector<double> u_max;
  if (const auto it = status->find("u_max_V"); it != status->end() && it->is_array()) {
    for (const auto& v : *it) {
      if (v.is_number()) u_max.push_back(v.get<double>());
    }
  }
  const std::lock_guard lock(mutex_);
  snapshot_.u_max_V = u_max;
  snapshot_.status = std::move(status);
  snapshot_.status_connected = true;
  snapshot_.status_error.clear();
}

}  // namespace armctl::scope
