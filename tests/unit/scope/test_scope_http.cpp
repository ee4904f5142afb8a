// `armctl scope`'s web server over real sockets (scope_server.h, scope_front.h): requests that
// never finish their head, or send header lines without end, keep no one else out; a second
// Host header, a key given twice in a body and a since that is not a sequence number are
// refused; and a gains apply whose reload reply is lost is told by the daemon's status, never
// guessed (a fake daemon on a Unix socket that applies the reload and closes without a reply).
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "base/json.h"
#include "scope/scope_frames.h"
#include "scope/scope_link.h"
#include "scope/scope_server.h"
#include "support/test_support.h"

namespace armctl::scope {
namespace scope_http_test {

constexpr const char* kToken = "0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef";

// A connected TCP socket to 127.0.0.1:port whose reads give up after seconds.
int connect_to(int port, int seconds = 20) {
  const int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  EXPECT_EQ(connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  const timeval limit{seconds, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &limit, sizeof limit);
  return fd;
}

// Sends bytes and reads the reply to its end ("" if none came before the read timeout).
std::string http_exchange(int port, const std::string& bytes) {
  const int fd = connect_to(port);
  EXPECT_EQ(send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL), static_cast<ssize_t>(bytes.size()));
  std::string reply;
  char buf[8192];
  for (ssize_t n; (n = recv(fd, buf, sizeof buf, 0)) > 0;) reply.append(buf, n);
  close(fd);
  return reply;
}

int status_of(const std::string& reply) {
  return reply.rfind("HTTP/1.1 ", 0) == 0 ? std::stoi(reply.substr(9, 3)) : 0;
}

std::string body_of(const std::string& reply) {
  const auto at = reply.find("\r\n\r\n");
  return at == std::string::npos ? "" : reply.substr(at + 4);
}

class ScopeHttp : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/armctl-scope-http-XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    std::ofstream(dir_ + "/dygraph.min.js") << "// dygraphs\n";
    std::ofstream(dir_ + "/dygraph.min.css") << "/* dygraphs */\n";
  }
  void TearDown() override {
    if (server_) server_->stop();
    if (serving_.joinable()) serving_.join();
    server_.reset();
    if (link_) link_->stop();
    std::filesystem::remove_all(dir_);
  }
  // The scope against the daemon at socket (none there: disconnected).
  void start(const std::string& socket, bool link = false) {
    frames_ = std::make_unique<FrameBuffer>(100, 60.0);
    link_ = std::make_unique<DaemonLink>(socket, *frames_, std::vector<std::string>{"y1"}, 100.0);
    if (link) link_->start();
    ServerOptions o;
    o.listen = {"127.0.0.1", 0};
    o.token = kToken;
    o.page_dir = test::source_path("share/scope");
    o.dygraphs_dir = dir_;
    o.gains_dir = dir_;
    server_ = std::make_unique<ScopeServer>(std::move(o), *link_, *frames_);
    port_ = server_->bind();
    serving_ = std::thread([this] { server_->serve(); });
  }
  std::string get(const std::string& path, const std::string& more_headers = "") {
    return http_exchange(port_, "GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1:" +
                                    std::to_string(port_) + "\r\n" + more_headers + "\r\n");
  }
  std::string post(const std::string& path, const std::string& body) {
    return http_exchange(port_, "POST " + path + " HTTP/1.1\r\nHost: 127.0.0.1:" +
                                    std::to_string(port_) + "\r\nX-Armctl-Token: " + kToken +
                                    "\r\nContent-Type: application/json\r\nContent-Length: " +
                                    std::to_string(body.size()) + "\r\n\r\n" + body);
  }

  std::string dir_;
  std::unique_ptr<FrameBuffer> frames_;
  std::unique_ptr<DaemonLink> link_;
  std::unique_ptr<ScopeServer> server_;
  std::thread serving_;
  int port_ = 0;
};

TEST_F(ScopeHttp, ConnectionsThatNeverFinishTheirHeadKeepNoOneOut) {
  start(dir_ + "/no-daemon.sock");
  // More than cpp-httplib's 8 threads, and more than the scope's cap: each has sent a request
  // line and one header, and will send no more.
  std::vector<int> slow;
  for (int i = 0; i < 40; ++i) {
    slow.push_back(connect_to(port_));
    const std::string part = "GET /api/status HTTP/1.1\r\nX-Slow: " + std::to_string(i) + "\r\n";
    ASSERT_EQ(send(slow.back(), part.data(), part.size(), MSG_NOSIGNAL),
              static_cast<ssize_t>(part.size()));
  }
  // A header line now and then: cpp-httplib's wait for each line (5 s) never runs out.
  std::atomic<bool> done{false};
  std::thread trickle([&] {
    while (!done) {
      for (const int fd : slow) (void)send(fd, "X-More: 1\r\n", 11, MSG_NOSIGNAL | MSG_DONTWAIT);
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
    }
  });
  const std::string reply = get("/api/status");
  done = true;
  trickle.join();
  EXPECT_EQ(status_of(reply), 200) << reply;
  EXPECT_NE(body_of(reply).find("\"connected\":false"), std::string::npos) << reply;
  for (const int fd : slow) close(fd);
}

TEST_F(ScopeHttp, HeaderLinesWithoutEndAreCutOffAtTheHeadsBound) {
  start(dir_ + "/no-daemon.sock");
  const int fd = connect_to(port_);
  std::string sent = "GET / HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port_) + "\r\n";
  (void)send(fd, sent.data(), sent.size(), MSG_NOSIGNAL);
  const std::string line = "X-Filler: " + std::string(990, 'x') + "\r\n";
  std::size_t total = sent.size();
  // 64 MiB would go in if the server read on; it stops reading at its bound (16 KiB) and
  // closes, and the sends fail once the socket buffers between are full.
  while (total < (std::size_t{64} << 20)) {
    const ssize_t n = send(fd, line.data(), line.size(), MSG_NOSIGNAL);
    if (n <= 0) break;
    total += static_cast<std::size_t>(n);
  }
  EXPECT_LT(total, std::size_t{16} << 20) << "the server took " << total << " bytes of head";
  close(fd);
  EXPECT_EQ(status_of(get("/api/status")), 200);
}

TEST_F(ScopeHttp, ASecondHostHeaderIsRefused) {
  start(dir_ + "/no-daemon.sock");
  // The first is ours, the second another site's: which one a check reads is the parser's
  // choice, so the request goes nowhere.
  const std::string reply = get("/api/status", "Host: evil.example\r\n");
  EXPECT_GE(status_of(reply), 400) << reply;
  EXPECT_LT(status_of(reply), 500) << reply;
  EXPECT_EQ(body_of(reply).find("\"status\""), std::string::npos) << reply;
  EXPECT_EQ(status_of(get("/api/status")), 200);
}

TEST_F(ScopeHttp, AKeyGivenTwiceInAGainsBodyIsRefused) {
  start(dir_ + "/no-daemon.sock");
  const std::string reply = post("/api/gains", R"({"gains": {"Ko": [1, 1], "Ko": [11, 6]}})");
  EXPECT_EQ(status_of(reply), 400) << reply;
  EXPECT_NE(body_of(reply).find("'Ko'"), std::string::npos) << reply;
  const std::string outer = post("/api/command", R"({"cmd": "stop", "cmd": "start"})");
  EXPECT_EQ(status_of(outer), 400) << outer;
}

TEST_F(ScopeHttp, ASinceThatIsNotASequenceNumberIsRefused) {
  start(dir_ + "/no-daemon.sock");
  for (const char* since : {"-1", "+1", "18446744073709551616", "1x", "%201"}) {
    const std::string reply = get(std::string("/api/frames?since=") + since);
    EXPECT_EQ(status_of(reply), 400) << since << ": " << reply;
  }
  EXPECT_EQ(status_of(get("/api/frames?since=0")), 200);
  EXPECT_EQ(status_of(get("/api/frames?since=18446744073709551615")), 200);
}

// A daemon on a Unix socket: status answers with config_file, reload makes its file the one
// in force and closes without replying (the reply lost, as to a timeout), subscribe is refused.
class FakeDaemon {
 public:
  FakeDaemon(std::string path, std::string config_file)
      : path_(std::move(path)), config_file_(std::move(config_file)) {
    fd_ = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::snprintf(a.sun_path, sizeof a.sun_path, "%s", path_.c_str());
    EXPECT_EQ(bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    EXPECT_EQ(listen(fd_, 16), 0);
    thread_ = std::thread([this] { serve(); });
  }
  ~FakeDaemon() {
    stop_ = true;
    thread_.join();
    close(fd_);
  }
  std::atomic<int> reloads{0};

 private:
  void serve() {
    while (!stop_) {
      pollfd p{fd_, POLLIN, 0};
      if (poll(&p, 1, 20) <= 0) continue;
      const int c = accept(fd_, nullptr, nullptr);
      std::string line;
      char ch;
      while (line.find('\n') == std::string::npos && recv(c, &ch, 1, 0) == 1) line += ch;
      const Json request = Json::parse(line, nullptr, false);
      const std::string cmd = request.is_object() ? request.value("cmd", "") : "";
      std::string reply;
      if (cmd == "status") {
        reply = json_text(Json{{"ok", true},
                               {"state", "Running"},
                               {"controller", "synthetic-velocity"},
                               {"config_file", config_file_},
                               {"config_hash", "h" + std::to_string(reloads.load())},
                               {"config_version", reloads.load()}});
      } else if (cmd == "reload") {
        config_file_ = request.value("file", "");
        ++reloads;
      } else {
        reply = R"({"ok":false,"error":"not here"})";
      }
      if (!reply.empty()) (void)send(c, (reply + "\n").data(), reply.size() + 1, MSG_NOSIGNAL);
      close(c);
    }
  }
  std::string path_, config_file_;
  int fd_ = -1;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

TEST_F(ScopeHttp, AnApplyWhoseReplyIsLostIsToldByTheDaemonsStatus) {
  const std::string config = dir_ + "/base.yaml";
  std::ofstream(config) << test::file_text(test::source_path("config/sim.yaml"));
  FakeDaemon daemon(dir_ + "/d.sock", config);
  start(dir_ + "/d.sock", true);
  for (int i = 0; i < 3000 && !link_->snapshot().status; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(link_->snapshot().status) << "the scope never had the fake daemon's status";
  const std::string reply = post("/api/gains", R"({"gains": {"Ko": [11, 6]}})");
  ASSERT_EQ(daemon.reloads.load(), 1) << reply;
  const Json body = Json::parse(body_of(reply), nullptr, false);
  ASSERT_TRUE(body.is_object()) << reply;
  EXPECT_EQ(body.value("ok", false), true) << reply;
  EXPECT_NE(body.value("message", "").find("applied"), std::string::npos) << reply;
  const std::string file = body.value("file", "");
  EXPECT_TRUE(std::filesystem::exists(file)) << "the file in force was removed: " << reply;
}

}  // namespace scope_http_test
}  // namespace armctl::scope
