#include "client/control_client.h"

#include <poll.h>
#include <sys/socket.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>
#include <utility>

#include "client/control_socket.h"
#include "client/errors.h"

namespace armctl {

ControlConnection::ControlConnection(const std::string& socket_path)
    : ControlConnection(connect_control_socket(socket_path), socket_path) {}

ControlConnection::ControlConnection(UniqueFd fd, std::string socket_path)
    : fd_(std::move(fd)), socket_path_(std::move(socket_path)) {}

void ControlConnection::send_line(std::string_view line) {
  std::string out(line);
  out += '\n';
  if (send(fd_.get(), out.data(), out.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(out.size())) {
    throw ClientError("send to " + socket_path_ + ": " + std::strerror(errno));
  }
}

ControlConnection::Received ControlConnection::receive() {
  char chunk[16384];
  const ssize_t n = recv(fd_.get(), chunk, sizeof chunk, 0);
  if (n < 0) {
    if (errno == EINTR || errno == EAGAIN) return Received::kInterrupted;
    throw ClientError(socket_path_ + ": " + std::strerror(errno));
  }
  if (n == 0) return Received::kClosed;
  pending_.append(chunk, static_cast<std::size_t>(n));
  return Received::kBytes;
}

bool ControlConnection::take_line(std::string& line) {
  const auto nl = pending_.find('\n');
  if (nl == std::string::npos) {
    if (pending_.size() > kMaxReplyLineBytes) {
      throw ClientError(socket_path_ + ": a line over 1 MiB");
    }
    return false;
  }
  line = pending_.substr(0, nl);
  pending_.erase(0, nl + 1);
  return true;
}

ControlConnection::Wait ControlConnection::next_line(std::string& line, int timeout_ms) {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point deadline = Clock::now() + std::chrono::milliseconds(timeout_ms);
  while (!take_line(line)) {
    const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - Clock::now()).count();
    if (left <= 0) return Wait::kTimeout;
    pollfd p{fd_.get(), POLLIN, 0};
    const int ready = poll(&p, 1, static_cast<int>(left));
    if (ready < 0 && errno != EINTR) {
      throw ClientError(socket_path_ + ": " + std::strerror(errno));
    }
    if (ready > 0 && receive() == Received::kClosed) return Wait::kClosed;
  }
  return Wait::kLine;
}

std::string no_reply_message(const std::string& socket_path, int timeout_ms) {
  return socket_path + ": no reply from armctld within " + std::to_string(timeout_ms) + " ms";
}

std::string control_request(const std::string& socket_path, const std::string& request_line,
                            int timeout_ms) {
  ControlConnection connection(socket_path);
  connection.send_line(request_line);
  std::string reply;
  switch (connection.next_line(reply, timeout_ms)) {
    case ControlConnection::Wait::kLine:
      return reply;
    case ControlConnection::Wait::kTimeout:
      throw ClientError(no_reply_message(socket_path, timeout_ms));
    case ControlConnection::Wait::kClosed:
      break;
  }
  throw ClientError(socket_path + ": connection closed");
}

}  // namespace armctl
