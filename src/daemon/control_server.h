// The control socket's server side, run by the supervisor thread: the listening socket (made
// never more open than its final mode, held by a single-instance lock), the clients, request
// framing, and fair service. Every step is non-blocking, and the work done per wake-up is
// bounded, so that no client, however it behaves, delays a `stop`, a signal or another client
// by more than one request's handling:
//  - at most `max_clients`; when full, the client that has been quiet the longest is dropped
//    (told why) so that a new one always gets in;
//  - a request line must be finished within `partial_deadline`, and a client that sends
//    nothing for `idle_timeout` is closed;
//  - requests are answered one per client per round, round-robin, until `work_budget` is
//    spent; what is left waits for the next wake-up (has_queued_work()), after the signals;
//  - a client with `max_queued_requests` unanswered requests, or whose replies it does not
//    read, is not read from until it catches up; past `max_pending_output`, or after
//    `stalled_reader_timeout` without taking any reply, it is dropped.
#pragma once

#include <poll.h>
#include <sys/types.h>

#include <chrono>
#include <cstddef>
#include <deque>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "base/unique_fd.h"
#include "config/config.h"
#include "protocol/protocol.h"

namespace armctl {

struct ControlServerLimits {
  std::size_t max_clients = 32;
  std::size_t max_pending_output = 64u << 10;  // bytes of replies a client has not read
  std::size_t max_queued_requests = 16;        // read but not yet answered, per client
  std::chrono::milliseconds work_budget{10};   // answering, per wake-up
  std::chrono::milliseconds partial_deadline{5000};
  std::chrono::milliseconds idle_timeout{60000};
  // A client that takes none of its pending replies for this long is dropped.
  std::chrono::milliseconds stalled_reader_timeout{10000};
};

// Who sent a request (SO_PEERCRED at accept).
struct PeerCredentials {
  pid_t pid = 0;
  uid_t uid = 0;
  gid_t gid = 0;
};

class ControlServer {
 public:
  using Handler = std::function<std::string(const Request&, const PeerCredentials&)>;
  // A subscribe request's connection (non-blocking), its unread replies so far in
  // pending_output: nullopt once the connection is no longer this server's (pending_output
  // taken), or the refusal, answered as an error reply (the connection stays a control one).
  using HandOver = std::function<std::optional<std::string>(
      int fd, const PeerCredentials& peer, const Request& r, std::string& pending_output)>;
  using Clock = std::chrono::steady_clock;

  explicit ControlServer(const ControlServerLimits& limits = {}) : limits_(limits) {}
  ~ControlServer();
  ControlServer(const ControlServer&) = delete;
  ControlServer& operator=(const ControlServer&) = delete;

  // Takes PATH.lock (flock; a second daemon is refused naming the first's PID), refuses
  // anything at PATH but a stale socket, binds (the file is created 0600, given to
  // socket.group, then set to socket.mode: never more open than that), and listens. false
  // with error set ("socket.path X: ...").
  [[nodiscard]] bool open(const SocketConfig& s, std::string& error);
  // Closes every client and the listening socket, and removes the socket file if it is still
  // the one this server made.
  void close();

  // The descriptors to poll, appended to fds; service() takes the same vector back.
  void add_pollfds(std::vector<pollfd>& fds) const;
  // After poll(): reads, accepts, answers (within the budget), writes, expires clients.
  // fds[first...] are the entries add_pollfds() appended. A subscribe request goes to
  // hand_over (refused when there is none); every other request to handle.
  void service(const std::vector<pollfd>& fds, std::size_t first, const Handler& handle,
               const HandOver& hand_over = {});
  // Requests read but not yet answered: the caller polls with a zero timeout.
  [[nodiscard]] bool has_queued_work() const noexcept;
  [[nodiscard]] std::size_t clients() const noexcept { return clients_.size(); }
  [[nodiscard]] std::uint64_t dropped_clients() const noexcept { return dropped_; }
  // Connections that became telemetry streams.
  [[nodiscard]] std::uint64_t handed_over() const noexcept { return handed_over_; }

 private:
  struct Client {
    UniqueFd fd;
    PeerCredentials peer;
    RequestFramer framer;
    std::deque<RequestFramer::Item> queued;
    std::string out;
    Clock::time_point last_input;
    Clock::time_point partial_since;  // when the unfinished line began (framer pending)
    Clock::time_point output_since;   // when the pending replies last moved (or began)
    bool peer_done = false;           // the client shut its side down
  };

  void accept_clients(Clock::time_point now);
  void drop(Client& c, const std::string& why);
  void read_from(Client& c, Clock::time_point now);
  void answer(const Handler& handle, const HandOver& hand_over);
  // A subscribe request: true if the connection went to hand_over.
  bool try_hand_over(Client& c, const Request& r, const HandOver& hand_over);
  void write_to(Client& c, Clock::time_point now);
  void expire(Client& c, Clock::time_point now);
  [[nodiscard]] bool wants_input(const Client& c) const noexcept;

  ControlServerLimits limits_;
  UniqueFd listen_fd_;
  UniqueFd lock_fd_;
  std::string path_;
  dev_t socket_dev_ = 0;
  ino_t socket_ino_ = 0;
  std::vector<Client> clients_;
  std::size_t next_turn_ = 0;  // round-robin: the client served first next time
  std::uint64_t dropped_ = 0;
  std::uint64_t handed_over_ = 0;
};

}  // namespace armctl
