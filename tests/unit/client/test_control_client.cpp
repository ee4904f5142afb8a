// The one control client: lines from the daemon whatever recv() cuts, its one line bound, a
// reply that does not come, a connection the daemon closes; and control_request against a tiny
// server on a real Unix socket.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

#include "client/control_client.h"
#include "protocol/client_messages.h"

namespace armctl {
namespace {

// A connected pair: the client's end in a ControlConnection, the daemon's end as a descriptor.
struct ClientSocketPair {
  ClientSocketPair() {
    int fds[2];
    if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds) != 0) std::abort();
    client.emplace(UniqueFd(fds[0]), "test.sock");
    daemon = UniqueFd(fds[1]);
  }
  void write(const std::string& bytes) const {
    ASSERT_EQ(::send(daemon.get(), bytes.data(), bytes.size(), MSG_NOSIGNAL),
              static_cast<ssize_t>(bytes.size()));
  }
  std::optional<ControlConnection> client;
  UniqueFd daemon;
};

TEST(ControlConnection, SendsTheLineWithItsNewline) {
  ClientSocketPair p;
  p.client->send_line(R"({"cmd":"status"})");
  char buf[64] = {};
  ASSERT_EQ(recv(p.daemon.get(), buf, sizeof buf, 0), 17);
  EXPECT_STREQ(buf, "{\"cmd\":\"status\"}\n");
}

TEST(ControlConnection, ReadsLinesWhateverTheChunks) {
  ClientSocketPair p;
  p.write(R"({"ok":)");
  std::string line;
  EXPECT_EQ(p.client->next_line(line, 30), ControlConnection::Wait::kTimeout);
  p.write("true}\n{\"type\":\"frame\"}\n");
  ASSERT_EQ(p.client->next_line(line, 1000), ControlConnection::Wait::kLine);
  EXPECT_EQ(line, R"({"ok":true})");
  ASSERT_EQ(p.client->next_line(line, 1000), ControlConnection::Wait::kLine);
  EXPECT_EQ(line, R"({"type":"frame"})");
}

TEST(ControlConnection, TimesOutWhenNoLineComes) {
  ClientSocketPair p;
  std::string line = "untouched";
  const auto begin = std::chrono::steady_clock::now();
  EXPECT_EQ(p.client->next_line(line, 100), ControlConnection::Wait::kTimeout);
  EXPECT_GE(std::chrono::steady_clock::now() - begin, std::chrono::milliseconds(100));
  EXPECT_EQ(line, "untouched");
}

TEST(ControlConnection, TellsAClosedConnection) {
  ClientSocketPair p;
  p.write("{\"ok\":tr");  // an unfinished line is no line
  p.daemon.reset();
  std::string line;
  EXPECT_EQ(p.client->next_line(line, 1000), ControlConnection::Wait::kClosed);
}

TEST(ControlConnection, RefusesALineOverTheBound) {
  ClientSocketPair p;
  // More than the socket buffer holds: the writer runs beside the reader.
  std::thread writer([&] {
    const std::string run(kMaxReplyLineBytes + 2, 'x');
    ::send(p.daemon.get(), run.data(), run.size(), MSG_NOSIGNAL);
  });
  std::string line;
  try {
    while (p.client->next_line(line, 5000) == ControlConnection::Wait::kLine) {
    }
    ADD_FAILURE() << "no error for an endless line";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "test.sock: a line over 1 MiB");
  }
  p.client.reset();  // the writer's send ends
  writer.join();
}

TEST(ControlConnection, TakesALineOfExactlyTheBound) {
  ClientSocketPair p;
  // The bound's bytes first, the newline once the reader holds them all: an unfinished line of
  // exactly the bound is no fault.
  std::thread writer([&] {
    const std::string run(kMaxReplyLineBytes, 'x');
    ::send(p.daemon.get(), run.data(), run.size(), MSG_NOSIGNAL);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    ::send(p.daemon.get(), "\n", 1, MSG_NOSIGNAL);
  });
  std::string line;
  ControlConnection::Wait got = ControlConnection::Wait::kTimeout;
  EXPECT_NO_THROW(got = p.client->next_line(line, 5000));
  EXPECT_EQ(got, ControlConnection::Wait::kLine);
  EXPECT_EQ(line.size(), kMaxReplyLineBytes);
  writer.join();
}

// A daemon that answers one connection on a Unix socket in a fresh directory.
class TinyDaemon {
 public:
  // answer: what to do with the connection after reading the request (into request_).
  explicit TinyDaemon(std::function<void(int)> answer) {
    char tmpl[] = "/tmp/armctl-client-XXXXXX";
    if (mkdtemp(tmpl) == nullptr) std::abort();
    dir_ = tmpl;
    path_ = dir_ + "/armctl.sock";
    listener_ = UniqueFd(socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, path_.c_str(), sizeof(addr.sun_path) - 1);
    if (bind(listener_.get(), reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
        listen(listener_.get(), 1) != 0) {
      std::abort();
    }
    thread_ = std::thread([this, answer = std::move(answer)] {
      const UniqueFd peer(accept(listener_.get(), nullptr, nullptr));
      char buf[4096];
      const ssize_t n = recv(peer.get(), buf, sizeof buf, 0);
      if (n > 0) request_.assign(buf, static_cast<std::size_t>(n));
      answer(peer.get());
    });
  }
  ~TinyDaemon() {
    if (thread_.joinable()) thread_.join();
    unlink(path_.c_str());
    rmdir(dir_.c_str());
  }
  [[nodiscard]] const std::string& path() const { return path_; }
  // The request as it came (after the exchange).
  const std::string& request() {
    thread_.join();
    return request_;
  }

 private:
  std::string dir_, path_, request_;
  UniqueFd listener_;
  std::thread thread_;
};

void say(int fd, const std::string& text) {
  ASSERT_EQ(::send(fd, text.data(), text.size(), MSG_NOSIGNAL), static_cast<ssize_t>(text.size()));
}

TEST(ControlRequest, ReturnsTheErrorReplyLine) {
  TinyDaemon daemon([](int fd) { say(fd, "{\"ok\":false,\"error\":\"not in Fault\"}\n"); });
  const std::string reply =
      control_request(daemon.path(), request_line(RequestCommand::kClearFault));
  EXPECT_EQ(daemon.request(), "{\"cmd\":\"clear-fault\"}\n");
  std::string why;
  const auto read = read_reply(reply, why);
  ASSERT_TRUE(read.has_value()) << why;
  EXPECT_FALSE(read->ok);
  EXPECT_EQ(read->error, "not in Fault");
}

TEST(ControlRequest, NamesTheSocketWhenNoReplyComes) {
  TinyDaemon daemon([](int) { std::this_thread::sleep_for(std::chrono::milliseconds(300)); });
  try {
    (void)control_request(daemon.path(), R"({"cmd":"status"})", 100);
    ADD_FAILURE() << "no timeout";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), daemon.path() + ": no reply from armctld within 100 ms");
  }
}

TEST(ControlRequest, NamesTheSocketWhenTheDaemonHangsUp) {
  TinyDaemon daemon([](int fd) { say(fd, "{\"ok\":"); });
  try {
    (void)control_request(daemon.path(), R"({"cmd":"status"})", 2000);
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), daemon.path() + ": connection closed");
  }
}

}  // namespace
}  // namespace armctl
