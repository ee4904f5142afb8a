// The control socket's server (daemon/control_server.h), driven as the supervisor drives
// it, against real Unix sockets: the socket file's mode whatever the umask, the single-instance
// lock, what it refuses to replace, and fair, bounded service against idle, slow, flooding and
// non-reading clients.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "daemon/control_server.h"

namespace armctl {
namespace control_server_test {

using namespace std::chrono_literals;

class ControlServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/armctl-server-XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    cfg_.path = dir_ + "/armctl.sock";
    cfg_.mode = 0660;
  }
  void TearDown() override {
    for (const int fd : clients_) close(fd);
    std::filesystem::remove_all(dir_);
  }

  int connect_client() {
    const int fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", cfg_.path.c_str());
    EXPECT_EQ(connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0) << cfg_.path;
    clients_.push_back(fd);
    return fd;
  }

  // Runs the server's wake-ups (poll with the daemon's timeouts) until done() holds, at least
  // once, and at most for a deadline that only a broken server reaches: the tests wait for
  // what must happen, not for a time a loaded machine may not keep.
  template <typename Done>
  bool pump_until(ControlServer& server, Done done, std::chrono::milliseconds limit = 60s) {
    const auto until = std::chrono::steady_clock::now() + limit;
    std::vector<pollfd> fds;
    do {
      fds.clear();
      server.add_pollfds(fds);
      (void)poll(fds.data(), fds.size(), server.has_queued_work() ? 0 : 5);
      server.service(
          fds, 0,
          [this](const Request& r, const PeerCredentials&) {
            handled_.push_back(to_string(r.command));
            return std::string("{\"ok\":true,\"cmd\":\"") + to_string(r.command) + "\"}";
          },
          hand_over_);
      if (done()) return true;
    } while (std::chrono::steady_clock::now() < until);
    return false;
  }
  // Takes what the server sent to fd into inbox_[fd]; true once it holds `text`.
  bool got(int fd, const std::string& text) {
    inbox_[fd] += received(fd);
    return inbox_[fd].find(text) != std::string::npos;
  }

  // What a client has been sent so far (non-blocking).
  static std::string received(int fd) {
    std::string all;
    char buf[65536];
    for (;;) {
      const ssize_t n = recv(fd, buf, sizeof buf, MSG_DONTWAIT);
      if (n <= 0) break;
      all.append(buf, static_cast<std::size_t>(n));
    }
    return all;
  }
  static bool closed_by_peer(int fd) {
    char c;
    return recv(fd, &c, 1, MSG_DONTWAIT) == 0;
  }
  static void send_all(int fd, const std::string& s) {
    ASSERT_EQ(send(fd, s.data(), s.size(), MSG_NOSIGNAL), static_cast<ssize_t>(s.size()));
  }

  std::string dir_;
  SocketConfig cfg_;
  std::vector<int> clients_;
  std::vector<std::string> handled_;
  std::map<int, std::string> inbox_;
  ControlServer::HandOver hand_over_;  // none: subscribe is refused
};

TEST_F(ControlServerTest, TheSocketHasItsModeWhateverTheUmask) {
  const mode_t old = umask(0);  // the most permissive caller
  ControlServer server;
  std::string error;
  const bool ok = server.open(cfg_, error);
  umask(old);
  ASSERT_TRUE(ok) << error;
  struct stat st {};
  ASSERT_EQ(lstat(cfg_.path.c_str(), &st), 0);
  EXPECT_TRUE(S_ISSOCK(st.st_mode));
  EXPECT_EQ(st.st_mode & 07777, 0660u);
  server.close();
  EXPECT_FALSE(std::filesystem::exists(cfg_.path)) << "close() removes its own socket file";
}

TEST_F(ControlServerTest, ASecondServerIsRefusedNamingTheFirstsPid) {
  ControlServer first, second;
  std::string error;
  ASSERT_TRUE(first.open(cfg_, error)) << error;
  // Even with the first's socket file gone (rm by hand), the lock keeps the second out.
  std::filesystem::remove(cfg_.path);
  EXPECT_FALSE(second.open(cfg_, error));
  EXPECT_EQ(error, "socket.path " + cfg_.path + ": another armctld (PID " +
                       std::to_string(getpid()) + ") is running (it holds " + cfg_.path + ".lock)");
  first.close();
  ASSERT_TRUE(second.open(cfg_, error)) << error;
}

TEST_F(ControlServerTest, OnlyAStaleSocketIsReplaced) {
  std::string error;
  {
    std::ofstream(cfg_.path) << "somebody's notes\n";
    ControlServer server;
    EXPECT_FALSE(server.open(cfg_, error));
    EXPECT_EQ(error, "socket.path " + cfg_.path +
                         " is a regular file, not a socket; refusing to "
                         "replace it");
    EXPECT_TRUE(std::filesystem::is_regular_file(cfg_.path)) << "the file was deleted";
    std::filesystem::remove(cfg_.path);
  }
  {
    std::filesystem::create_directory(cfg_.path);
    ControlServer server;
    EXPECT_FALSE(server.open(cfg_, error));
    EXPECT_EQ(error,
              "socket.path " + cfg_.path + " is a directory, not a socket; refusing to replace it");
    std::filesystem::remove(cfg_.path);
  }
  {
    // A stale socket (a crashed daemon's: bound, never listening now) is removed and replaced.
    const int stale = socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", cfg_.path.c_str());
    const int bound = bind(stale, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
    close(stale);
    ASSERT_EQ(bound, 0);
    ControlServer server;
    EXPECT_TRUE(server.open(cfg_, error)) << error;
  }
}

TEST_F(ControlServerTest, IdleClientsCannotLockANewOneOut) {
  ControlServerLimits limits;
  limits.max_clients = 4;
  ControlServer server(limits);
  std::string error;
  ASSERT_TRUE(server.open(cfg_, error)) << error;
  std::vector<int> idle;
  for (std::size_t i = 0; i < 4; ++i) {
    idle.push_back(connect_client());
    ASSERT_TRUE(pump_until(server, [&] { return server.clients() == i + 1; }));
  }
  const int late = connect_client();
  send_all(late, "{\"cmd\":\"stop\"}\n");
  EXPECT_TRUE(pump_until(server, [&] { return got(late, "\n"); }));
  EXPECT_EQ(inbox_[late], "{\"ok\":true,\"cmd\":\"stop\"}\n");
  // The one quiet the longest (the first) made room, and was told why.
  EXPECT_TRUE(got(idle[0], "the daemon has too many clients"));
  EXPECT_EQ(server.clients(), 4u);
}

TEST_F(ControlServerTest, AnUnfinishedRequestAndAnIdleClientTimeOut) {
  ControlServerLimits limits;
  limits.partial_deadline = 100ms;
  limits.idle_timeout = 3000ms;
  ControlServer server(limits);
  std::string error;
  ASSERT_TRUE(server.open(cfg_, error)) << error;
  const auto t0 = std::chrono::steady_clock::now();
  const int slow = connect_client();
  const int quiet = connect_client();
  send_all(slow, "{\"cmd\":");  // never finished
  EXPECT_TRUE(pump_until(server, [&] { return got(slow, "request not finished within 100 ms"); }));
  EXPECT_TRUE(closed_by_peer(slow));
  // The quiet one is closed only after its own, longer timeout (unless this machine stalled
  // for 3 s, which the check below allows for).
  const bool quiet_closed_early = closed_by_peer(quiet);
  EXPECT_TRUE(!quiet_closed_early || std::chrono::steady_clock::now() - t0 >= 3000ms);
  EXPECT_TRUE(pump_until(server, [&] { return got(quiet, "idle for 3000 ms"); }));
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 3000ms) << "closed before its idle timeout";
  EXPECT_TRUE(closed_by_peer(quiet));
  EXPECT_TRUE(pump_until(server, [&] { return server.clients() == 0; }));
}

// One client floods pipelined requests it never reads the replies of; another's single
// request is answered in the first round, before the flood's second.
TEST_F(ControlServerTest, AFloodDoesNotDelayAnotherClientsRequest) {
  ControlServer server;
  std::string error;
  ASSERT_TRUE(server.open(cfg_, error)) << error;
  const int flood = connect_client();
  const int other = connect_client();
  ASSERT_TRUE(pump_until(server, [&] { return server.clients() == 2; }));
  std::string burst;
  for (int i = 0; i < 3000; ++i) burst += "{\"cmd\":\"status\"}\n";
  // Non-blocking: as much as the socket takes.
  (void)send(flood, burst.data(), burst.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
  send_all(other, "{\"cmd\":\"stop\"}\n");
  EXPECT_TRUE(pump_until(server, [&] { return got(other, "\n"); }));
  const auto stop_at = std::find(handled_.begin(), handled_.end(), "stop");
  ASSERT_NE(stop_at, handled_.end()) << "the other client's stop was not answered";
  EXPECT_LE(stop_at - handled_.begin(), 1) << "the stop waited behind the flood";
  EXPECT_EQ(inbox_[other], "{\"ok\":true,\"cmd\":\"stop\"}\n");
}

// A client that never reads its replies is not read from once they back up (the server never
// buffers more than max_pending_output for it), and is dropped when it takes none of them for
// stalled_reader_timeout.
TEST_F(ControlServerTest, AClientThatNeverReadsIsPausedThenDropped) {
  ControlServerLimits limits;
  limits.stalled_reader_timeout = 300ms;
  ControlServer server(limits);
  std::string error;
  ASSERT_TRUE(server.open(cfg_, error)) << error;
  const int deaf = connect_client();
  int rcvbuf = 4096;  // a small receive buffer: its replies back up soon
  setsockopt(deaf, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
  std::string burst;
  for (int i = 0; i < 20000; ++i) burst += "{\"cmd\":\"status\"}\n";
  (void)send(deaf, burst.data(), burst.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
  const int other = connect_client();
  send_all(other, "{\"cmd\":\"stop\"}\n");
  EXPECT_TRUE(pump_until(server, [&] { return got(other, "stop"); }));
  EXPECT_TRUE(pump_until(server, [&] { return server.clients() == 1; }))
      << "the client that never reads was not dropped";
  EXPECT_LT(handled_.size(), 20000u) << "it was served as if it read its replies";
}

TEST_F(ControlServerTest, PipelinedRequestsAreAnsweredInOrder) {
  ControlServer server;
  std::string error;
  ASSERT_TRUE(server.open(cfg_, error)) << error;
  const int c = connect_client();
  send_all(c, "{\"cmd\":\"start\"}\n{\"cmd\":\"stop\"}\n{\"cmd\":\"status\"}\n");
  EXPECT_TRUE(pump_until(server, [&] { return got(c, "status"); }));
  EXPECT_EQ(handled_, (std::vector<std::string>{"start", "stop", "status"}));
  EXPECT_EQ(inbox_[c],
            "{\"ok\":true,\"cmd\":\"start\"}\n{\"ok\":true,\"cmd\":\"stop\"}\n"
            "{\"ok\":true,\"cmd\":\"status\"}\n");
}

// A client that half-closes after its request (socat, nc -N) is still answered.
TEST_F(ControlServerTest, AHalfClosedClientIsStillAnswered) {
  ControlServer server;
  std::string error;
  ASSERT_TRUE(server.open(cfg_, error)) << error;
  const int c = connect_client();
  send_all(c, "{\"cmd\":\"stop\"}\n");
  shutdown(c, SHUT_WR);
  EXPECT_TRUE(pump_until(server, [&] { return server.clients() == 0; }));
  EXPECT_TRUE(got(c, "stop"));
  EXPECT_EQ(inbox_[c], "{\"ok\":true,\"cmd\":\"stop\"}\n");
}

// A subscribe request hands its connection over with the replies not yet sent; what the
// client pipelined after it is never answered. A refused hand-over is an error reply, and the
// connection stays a control connection.
TEST_F(ControlServerTest, SubscribeHandsTheConnectionOverWithItsPendingReplies) {
  ControlServer server;
  std::string error;
  ASSERT_TRUE(server.open(cfg_, error)) << error;
  int taken_fd = -1;
  std::string taken_pending;
  double taken_rate = 0.0;
  hand_over_ = [&](int fd, const PeerCredentials&, const Request& r, std::string& pending) {
    taken_fd = fd;
    taken_rate = r.rate_hz;
    taken_pending = std::move(pending);
    return std::optional<std::string>();
  };
  const int c = connect_client();
  send_all(c, "{\"cmd\":\"status\"}\n{\"cmd\":\"subscribe\",\"rate_hz\":50}\n{\"cmd\":\"stop\"}\n");
  ASSERT_TRUE(pump_until(server, [&] { return taken_fd >= 0; }));
  EXPECT_EQ(taken_rate, 50.0);
  EXPECT_EQ(taken_pending, "{\"ok\":true,\"cmd\":\"status\"}\n");
  pump_until(
      server, [] { return false; }, 50ms);
  EXPECT_EQ(handled_, std::vector<std::string>{"status"}) << "stop came after the subscribe";
  EXPECT_EQ(server.clients(), 0u);
  EXPECT_EQ(server.handed_over(), 1u);
  EXPECT_EQ(server.dropped_clients(), 0u);
  // The descriptor is the taker's: still open, the same connection.
  ASSERT_EQ(send(taken_fd, "hello\n", 6, MSG_NOSIGNAL), 6);
  EXPECT_TRUE(got(c, "hello\n"));
  close(taken_fd);

  hand_over_ = [](int, const PeerCredentials&, const Request&, std::string&) {
    return std::optional<std::string>("too many subscribers (16)");
  };
  const int d = connect_client();
  send_all(d, "{\"cmd\":\"subscribe\"}\n{\"cmd\":\"status\"}\n");
  ASSERT_TRUE(pump_until(server, [&] { return got(d, "\"cmd\":\"status\""); }));
  EXPECT_NE(inbox_[d].find("{\"ok\":false,\"error\":\"too many subscribers (16)\"}\n"),
            std::string::npos)
      << inbox_[d];
  EXPECT_EQ(server.handed_over(), 1u);
}

}  // namespace control_server_test
}  // namespace armctl
