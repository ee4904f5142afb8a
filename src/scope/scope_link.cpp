#include "scope/scope_link.h"

#include <poll.h>
#include <sys/socket.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <utility>

#include "client/control_socket.h"
#include "scope/errors.h"

namespace armctl::scope {

namespace {

// A frame line is a few hundred bytes; a longer one is not the protocol.
constexpr std::size_t kMaxStreamLine = std::size_t{64} * 1024;
// How often a blocked read looks at stop() [ms].
constexpr int kStreamPollMs = 200;

// Lines from a connected socket; closes it when done.
class SocketLines {
 public:
  explicit SocketLines(UniqueFd fd) : fd_(std::move(fd)) {}

  void send_line(const std::string& line) {
    const std::string out = line + "\n";
    if (send(fd_.get(), out.data(), out.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(out.size())) {
      throw ScopeError(std::string("send: ") + std::strerror(errno));
    }
  }
  // The next line into line: true; false on a timeout (line untouched); throws at the end of
  // the stream or on an error.
  bool next(std::string& line, int timeout_ms) {
    for (;;) {
      if (const auto nl = pending_.find('\n'); nl != std::string::npos) {
        line = pending_.substr(0, nl);
        pending_.erase(0, nl + 1);
        return true;
      }
      if (pending_.size() > kMaxStreamLine) throw ScopeError("stream line too long");
      pollfd p{fd_.get(), POLLIN, 0};
      const int ready = poll(&p, 1, timeout_ms);
      if (ready == 0) return false;
      if (ready < 0 && errno == EINTR) continue;
      char buf[8192];
      const ssize_t n = ready < 0 ? -1 : recv(fd_.get(), buf, sizeof buf, 0);
      if (n == 0) throw ScopeError("the daemon closed the stream");
      if (n < 0) throw ScopeError(std::string("recv: ") + std::strerror(errno));
      pending_.append(buf, static_cast<std::size_t>(n));
    }
  }

 private:
  UniqueFd fd_;
  std::string pending_;
};

double number_or_nan(const Json& v) {
  return v.is_number() ? v.get<double>() : std::numeric_limits<double>::quiet_NaN();
}

// The text of a reply's "error", or the whole reply.
std::string error_of(const Json& reply, const std::string& line) {
  const auto e = reply.find("error");
  return e != reply.end() && e->is_string() ? e->get<std::string>() : line;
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
  SocketLines lines(connect_control_socket(socket_path_));
  lines.send_line(
      json_text(Json{{"cmd", "subscribe"}, {"columns", columns_}, {"rate_hz", rate_hz_}}));
  std::string line;
  while (!lines.next(line, kStreamPollMs)) {
    const std::lock_guard lock(mutex_);
    if (stopping_) return "stopped";
  }
  const Json reply = Json::parse(line, nullptr, false);
  if (reply.is_discarded() || !reply.value("ok", false)) {
    throw ScopeError("subscribe refused: " + error_of(reply, line));
  }
  stream_columns_ = reply.value("columns", columns_);
  frames_.begin_session(stream_columns_);
  {
    const std::lock_guard lock(mutex_);
    snapshot_.stream_connected = true;
    snapshot_.stream_error.clear();
  }
  refresh_status();  // a new stream may be a new daemon
  for (;;) {
    if (lines.next(line, kStreamPollMs)) {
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
    line = control_request(socket_path_, R"({"cmd":"status"})", 2000);
  } catch (const std::exception& e) {
    const std::lock_guard lock(mutex_);
    snapshot_.status_connected = false;
    snapshot_.status_error = e.what();
    return;
  }
  auto status = std::make_shared<Json>(Json::parse(line, nullptr, false));
  if (status->is_discarded() || !status->is_object()) {
    const std::lock_guard lock(mutex_);
    snapshot_.status_connected = false;
    snapshot_.status_error = "unreadable status reply: " + line.substr(0, 200);
    return;
  }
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
