#include "commands/stream_cmd.h"

#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "base/json.h"
#include "base/stop_signals.h"
#include "cli/socket_flags.h"
#include "client/control_client.h"
#include "client/control_socket.h"
#include "commands/errors.h"
#include "commands/stream_datagram.h"
#include "protocol/client_messages.h"

namespace armctl {

namespace {

using Clock = std::chrono::steady_clock;

// The daemon answers a subscription at once; this only guards against a stuck peer [ms].
constexpr int kReplyTimeoutMs = 5000;

struct StreamFlags {
  std::optional<std::string> socket, config, udp, columns;
  std::optional<double> rate_hz, duration_s;
};

std::vector<std::string> split_columns(const std::string& list) {
  std::vector<std::string> out;
  std::size_t begin = 0;
  while (true) {
    const std::size_t comma = list.find(',', begin);
    const std::string name = list.substr(begin, comma - begin);
    if (name.empty()) throw UsageError("--columns: an empty column name in '" + list + "'");
    out.push_back(name);
    if (comma == std::string::npos) return out;
    begin = comma + 1;
  }
}

std::string subscribe_request(const StreamFlags& f) {
  ClientRequest req(RequestCommand::kSubscribe);
  if (f.columns) req.columns(split_columns(*f.columns));
  if (f.rate_hz) req.rate_hz(*f.rate_hz);
  return req.line();
}

// A connected, non-blocking UDP socket: a send never waits, and an ICMP port unreachable from
// an earlier datagram (no PlotJuggler listening yet) comes back as ECONNREFUSED on a later send,
// counted and carried on from.
class UdpSender {
 public:
  explicit UdpSender(const UdpTarget& target)
      : name_(target.host + ":" + std::to_string(target.port)) {
    addrinfo hints{};
    hints.ai_family = AF_INET;
    hints.ai_socktype = SOCK_DGRAM;
    addrinfo* found = nullptr;
    const std::string port = std::to_string(target.port);
    if (const int rc = getaddrinfo(target.host.c_str(), port.c_str(), &hints, &found); rc != 0) {
      throw CommandError("--udp: cannot resolve " + target.host + " as IPv4: " + gai_strerror(rc));
    }
    fd_ = UniqueFd(socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
    const int connected =
        fd_.get() < 0 ? -1 : connect(fd_.get(), found->ai_addr, found->ai_addrlen);
    const int e = errno;
    freeaddrinfo(found);
    if (connected != 0) throw CommandError("--udp " + name_ + ": " + std::strerror(e));
  }
  // True if the datagram went out whole; a failure is counted with its errno.
  bool send(const std::string& datagram) {
    const ssize_t n = ::send(fd_.get(), datagram.data(), datagram.size(), MSG_NOSIGNAL);
    if (n == static_cast<ssize_t>(datagram.size())) return true;
    ++errors_;
    last_error_ = n < 0 ? errno : EMSGSIZE;
    return false;
  }
  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] long long errors() const { return errors_; }
  [[nodiscard]] int last_error() const { return last_error_; }

 private:
  std::string name_;
  UniqueFd fd_;
  long long errors_ = 0;
  int last_error_ = 0;
};

struct Counts {
  long long frames = 0, frames_sent = 0, events = 0, events_sent = 0, unsendable = 0;
  long long daemon_dropped = 0;  // the last frame's `dropped`: the daemon counts it so far
};

class StreamSession {
 public:
  StreamSession(const StreamFlags& flags, std::optional<UdpSender> udp)
      : flags_(flags), udp_(std::move(udp)) {}
  int run(const std::string& socket_path);

 private:
  enum class Step { kGoOn, kEnd, kRefused };
  Step wait_and_read(ControlConnection& daemon);
  // What one recv brings, line by line; the end of the stream when the daemon closed it.
  Step read_lines(ControlConnection& daemon);
  Step take_line(const std::string& line);
  Step take_reply(const std::string& line);
  void forward(const std::string& line, const Json& parsed, StreamLineType type);
  [[nodiscard]] int poll_timeout_ms() const;
  void print_summary() const;

  StreamFlags flags_;
  std::optional<UdpSender> udp_;
  // SIGINT and SIGTERM end the stream instead of the process: one poll waits for them and the
  // socket.
  StopSignals signals_;
  bool subscribed_ = false;
  Clock::time_point reply_deadline_{}, end_time_{Clock::time_point::max()};
  std::string end_reason_;
  Counts counts_;
};

int StreamSession::run(const std::string& socket_path) {
  ControlConnection daemon(socket_path);
  daemon.send_line(subscribe_request(flags_));
  reply_deadline_ = Clock::now() + std::chrono::milliseconds(kReplyTimeoutMs);
  Step step = Step::kGoOn;
  while (step == Step::kGoOn) step = wait_and_read(daemon);
  if (step == Step::kRefused) return 1;
  print_summary();
  return 0;
}

int StreamSession::poll_timeout_ms() const {
  const Clock::time_point until = subscribed_ ? end_time_ : reply_deadline_;
  if (until == Clock::time_point::max()) return -1;
  const auto left = std::chrono::ceil<std::chrono::milliseconds>(until - Clock::now()).count();
  return left < 0 ? 0 : static_cast<int>(left);
}

StreamSession::Step StreamSession::wait_and_read(ControlConnection& daemon) {
  pollfd fds[2] = {{daemon.fd(), POLLIN, 0}, {signals_.fd(), POLLIN, 0}};
  if (poll(fds, 2, poll_timeout_ms()) < 0 && errno != EINTR) {
    throw CommandError(std::string("poll: ") + std::strerror(errno));
  }
  if (fds[1].revents & POLLIN) {
    if (const int signal_taken = signals_.take()) {
      end_reason_ = signal_taken == SIGINT ? "SIGINT" : "SIGTERM";
      return Step::kEnd;
    }
  }
  // Before the socket: at a high rate it is always readable, and --duration must still end it.
  const Clock::time_point now = Clock::now();
  if (subscribed_ && now >= end_time_) {
    end_reason_ = "--duration";
    return Step::kEnd;
  }
  if (!(fds[0].revents & (POLLIN | POLLHUP | POLLERR))) {
    if (!subscribed_ && now >= reply_deadline_) {
      throw CommandError(no_reply_message(daemon.socket_path(), kReplyTimeoutMs));
    }
    return Step::kGoOn;
  }
  return read_lines(daemon);
}

StreamSession::Step StreamSession::read_lines(ControlConnection& daemon) {
  const ControlConnection::Received received = daemon.receive();
  if (received == ControlConnection::Received::kInterrupted) return Step::kGoOn;
  if (received == ControlConnection::Received::kClosed) {
    if (!subscribed_) {
      throw CommandError(daemon.socket_path() + ": connection closed before a reply");
    }
    end_reason_ = "the daemon closed the connection";
    return Step::kEnd;
  }
  Step step = Step::kGoOn;
  for (std::string line; step == Step::kGoOn && daemon.take_line(line);) step = take_line(line);
  if (!udp_) std::fflush(stdout);
  return step;
}

StreamSession::Step StreamSession::take_reply(const std::string& line) {
  std::string unreadable;
  const std::optional<ControlReply> read = read_reply(line, unreadable);
  if (!read) throw CommandError(unreadable);
  if (!read->ok) {
    std::fprintf(stderr, "armctl stream: %s\n", read->error.c_str());
    return Step::kRefused;
  }
  const Json& reply = read->body;
  subscribed_ = true;
  if (flags_.duration_s) {
    end_time_ = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                   std::chrono::duration<double>(*flags_.duration_s));
  }
  if (udp_) {
    const auto columns = reply.find("columns");
    std::fprintf(stderr, "armctl stream: %zu columns at %s Hz to udp %s\n",
                 columns != reply.end() && columns->is_array() ? columns->size() : 0,
                 reply.value("rate_hz", Json()).dump().c_str(), udp_->name().c_str());
  } else {
    std::printf("%s\n", line.c_str());
  }
  return Step::kGoOn;
}

StreamSession::Step StreamSession::take_line(const std::string& line) {
  if (!subscribed_) return take_reply(line);
  const Json parsed = parse_stream_line(line);
  const StreamLineType type = stream_line_type(parsed);
  switch (type) {
    case StreamLineType::kFrame: {
      ++counts_.frames;
      const auto dropped = parsed.find("dropped");
      if (dropped != parsed.end() && dropped->is_number_integer()) {
        counts_.daemon_dropped = dropped->get<long long>();
      }
      break;
    }
    case StreamLineType::kState:
    case StreamLineType::kReload:
      ++counts_.events;
      break;
    case StreamLineType::kEnd: {
      const auto reason = parsed.find("reason");
      end_reason_ =
          "the daemon's end (" +
          (reason != parsed.end() && reason->is_string() ? reason->get<std::string>()
                                                         : std::string("no reason given")) +
          ")";
      break;
    }
    case StreamLineType::kUnknown:
      break;
  }
  forward(line, parsed, type);
  return type == StreamLineType::kEnd ? Step::kEnd : Step::kGoOn;
}

void StreamSession::forward(const std::string& line, const Json& parsed, StreamLineType type) {
  const bool frame = type == StreamLineType::kFrame;
  const bool event = type == StreamLineType::kState || type == StreamLineType::kReload;
  if (!udp_) {
    std::printf("%s\n", line.c_str());
    counts_.frames_sent += frame ? 1 : 0;
    counts_.events_sent += event ? 1 : 0;
    return;
  }
  if (!frame && !event) return;
  const std::optional<std::string> datagram = plotjuggler_datagram_from_json(parsed);
  if (!datagram) {
    ++counts_.unsendable;
  } else if (udp_->send(*datagram)) {
    ++(frame ? counts_.frames_sent : counts_.events_sent);
  }
}

void StreamSession::print_summary() const {
  std::string errors = "send errors 0";
  if (udp_) {
    errors = "send errors " + std::to_string(udp_->errors());
    if (udp_->errors() > 0)
      errors += std::string(" (last: ") + std::strerror(udp_->last_error()) + ")";
    if (counts_.unsendable > 0) errors += ", unsendable " + std::to_string(counts_.unsendable);
  }
  std::fprintf(stderr,
               "armctl stream: frames received %lld, sent %lld, dropped by the daemon %lld; "
               "events received %lld, sent %lld; %s; to %s; end: %s\n",
               counts_.frames, counts_.frames_sent, counts_.daemon_dropped, counts_.events,
               counts_.events_sent, errors.c_str(),
               udp_ ? ("udp " + udp_->name()).c_str() : "stdout", end_reason_.c_str());
}

int stream_command(const StreamFlags& flags) {
  const std::string path = control_socket_path(flags.socket, flags.config);
  std::optional<UdpSender> udp;
  try {
    if (flags.udp) udp.emplace(parse_udp_target(*flags.udp));
    StreamSession session(flags, std::move(udp));
    return session.run(path);
  } catch (const UsageError&) {
    throw;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "armctl stream: %s\n", e.what());
    return 2;
  }
}

}  // namespace

cli::Command add_stream_command(CLI::App& parent) {
  auto f = std::make_shared<StreamFlags>();
  CLI::App* app = parent.add_subcommand(
      "stream",
      "Subscribes to the daemon's telemetry stream: prints its lines (one JSON object each), or "
      "with --udp sends each frame and event to PlotJuggler's UDP Server as one JSON datagram");
  cli::socket_flags(*app, f->socket, f->config);
  cli::text(*app, "--udp", f->udp,
            "send datagrams to this IPv4 address or host name and port (PlotJuggler: 9870) "
            "instead of printing",
            "HOST:PORT");
  cli::text(*app, "--columns", f->columns,
            "the telemetry columns to stream, comma-separated (default: all)", "A,B,C");
  cli::number(*app, "--rate-hz", f->rate_hz,
              "frames per second (default 100, at most the loop's rate)", cli::kHertz);
  cli::number(*app, "--duration", f->duration_s, "stop after this long of streaming",
              cli::kSeconds);
  return {app, [f] { return stream_command(*f); }};
}

}  // namespace armctl
