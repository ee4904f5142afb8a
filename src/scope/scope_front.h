// `armctl scope`'s accept side, in front of cpp-httplib. cpp-httplib (0.11) gives each
// connection one thread of a pool of 8 for as long as it lasts and bounds the wait for each
// header line, never the whole head nor its size: eight connections that send a header line
// now and then hold every thread (the page's stop waits for ever), and one that sends header
// lines without end grows the process without bound. Here one thread does every socket's I/O,
// non-blocking: it reads a whole request (head and body) within a deadline and a size bound,
// caps the connections per peer and in total, and only then hands the complete request to a
// worker, which runs cpp-httplib's routing on it in memory; the reply goes back out from this
// thread, within a deadline of its own. No peer can hold a worker by being slow.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

namespace armctl::scope {

struct FrontLimits {
  std::size_t max_connections = 32;  // open at once, every peer
  std::size_t max_per_peer = 16;     // open at once from one peer (front_peer_key)
  std::size_t max_head_bytes = std::size_t{16} * 1024;  // request line and headers
  std::size_t max_body_bytes = std::size_t{64} * 1024;
  // The whole request, head and body, from the accept; then the whole reply.
  std::chrono::milliseconds request_deadline{5000};
  std::chrono::milliseconds reply_deadline{10000};
  std::size_t workers = 4;
  std::size_t accepts_per_round = 8;  // new connections per wake-up, after the open ones' input
};

// What the bytes of a request received so far say.
struct HeadCheck {
  enum class Verdict { kIncomplete, kComplete, kRefused };
  Verdict verdict = Verdict::kIncomplete;
  std::size_t request_bytes = 0;  // kComplete: the head and its body
  int status = 0;                 // kRefused: the HTTP status to answer
  std::string why;                // kRefused
};
// A head over max_head_bytes (431), a body over max_body_bytes (413), a Transfer-Encoding
// (501: the page sends Content-Length), a Content-Length that is not one decimal number, or a
// second Host or Content-Length header (400: two readers could each take another one) are
// refused; before its blank line, a head is incomplete.
[[nodiscard]] HeadCheck check_head(std::string_view received, const FrontLimits& limits);

using FrontClock = std::chrono::steady_clock;

// An open connection, as admission sees it.
struct ConnectionView {
  std::string peer;      // front_peer_key
  bool reading = false;  // still receiving its request (not with a worker, not replying)
  FrontClock::time_point accepted;
};
struct Admission {
  bool admit = false;
  // Connections to close first (indices into the list): when the peer, or everyone, is at
  // the cap, the one reading its request the longest (of that peer, or of the peer holding the
  // most) makes room, as the daemon's control socket drops the client quiet the longest.
  std::vector<std::size_t> evict;
};
[[nodiscard]] Admission admit_connection(const std::vector<ConnectionView>& open,
                                         const std::string& peer, const FrontLimits& limits);

// A connection past its deadline: reading since accepted, or replying since reply_began.
[[nodiscard]] bool front_overdue(bool reading, FrontClock::time_point accepted,
                                 FrontClock::time_point reply_began, FrontClock::time_point now,
                                 const FrontLimits& limits);

// Who a peer is, for the per-peer cap: on loopback, where every local user has the same
// address, the user owning the peer's socket ("uid:N", from /proc/net/tcp or tcp6); else its
// address ("ip:A").
[[nodiscard]] std::string front_peer_key(int connected_fd);

// A complete request's bytes, its peer's address and port -> the whole reply's bytes.
using FrontAnswer = std::function<std::string(const std::string& request,
                                              const std::string& peer_ip, int peer_port)>;

class Front {
 public:
  Front(const FrontLimits& limits, FrontAnswer answer);
  ~Front();
  Front(const Front&) = delete;
  Front& operator=(const Front&) = delete;

  // Binds host:port (0: any free port); returns the port, or -1 with errno set.
  int bind(const std::string& host, int port);
  // Serves until stop() (from any thread); the workers are joined before it returns.
  void serve();
  void stop();

 private:
  enum class Phase { kReading, kWorking, kReplying };
  struct Connection {
    int fd = -1;
    std::string peer, ip;
    int port = 0;
    Phase phase = Phase::kReading;
    std::string in, out;
    std::size_t sent = 0;
    FrontClock::time_point accepted, reply_began;
  };
  struct Job {
    std::uint64_t id;
    std::string request, ip;
    int port;
  };

  void accept_new(FrontClock::time_point now);
  void read_from(std::uint64_t id, Connection& c);
  void write_to(Connection& c);
  void reply_now(Connection& c, std::string reply);
  void take_answers();
  void expire(FrontClock::time_point now);
  void close_connection(std::uint64_t id);
  void worker();
  void wake() const;

  FrontLimits limits_;
  FrontAnswer answer_;
  int listen_fd_ = -1;
  int wake_fd_ = -1;  // eventfd: stop() and the workers' answers
  std::uint64_t next_id_ = 1;
  std::map<std::uint64_t, Connection> connections_;  // the serving thread's own

  std::mutex mutex_;  // guards the four below (serving thread and workers)
  std::condition_variable work_;
  std::deque<Job> jobs_;
  std::vector<std::pair<std::uint64_t, std::string>> answers_;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace armctl::scope
