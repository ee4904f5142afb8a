// One connection to the daemon's control socket as every client uses it: a request line out,
// reply and stream lines back, each bounded by kMaxReplyLineBytes.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include "base/unique_fd.h"

namespace armctl {

// The longest line a client accepts from the daemon [bytes]. The daemon bounds the requests it
// reads (kMaxRequestBytes, 4 KiB) but not what it writes; its replies and stream lines are a few
// KiB (a frame of every column, a status with its gains and timing), so 1 MiB, the stream's
// bound, holds any of them many times over and still stops a peer that never ends its line.
inline constexpr std::size_t kMaxReplyLineBytes = std::size_t{1} << 20;

class ControlConnection {
 public:
  // Connects to socket_path (connect_control_socket's errors).
  explicit ControlConnection(const std::string& socket_path);
  // An already connected stream socket; socket_path names it in errors.
  ControlConnection(UniqueFd fd, std::string socket_path);

  [[nodiscard]] int fd() const { return fd_.get(); }
  [[nodiscard]] const std::string& socket_path() const { return socket_path_; }

  // line and its newline, whole; throws std::runtime_error "send to PATH: ...".
  void send_line(std::string_view line);

  enum class Received { kBytes, kClosed, kInterrupted };
  // One recv, to call when fd() is readable: the bytes are kept for take_line. Throws
  // std::runtime_error "PATH: <errno text>" on an error.
  Received receive();
  // The next whole line received so far, without its '\n': true; false when none is whole.
  // Throws std::runtime_error "PATH: a line over 1 MiB" once an unfinished line passes the bound.
  bool take_line(std::string& line);

  enum class Wait { kLine, kTimeout, kClosed };
  // The next line, waiting up to timeout_ms in all for it (bytes that come meanwhile are kept).
  Wait next_line(std::string& line, int timeout_ms);

 private:
  UniqueFd fd_;
  std::string socket_path_;
  std::string pending_;  // received, not yet taken
};

// "PATH: no reply from armctld within N ms".
[[nodiscard]] std::string no_reply_message(const std::string& socket_path, int timeout_ms);

// Sends one request line and returns the daemon's one-line reply. Throws std::runtime_error
// naming the socket: no reply within timeout_ms, the connection closed, an I/O error.
[[nodiscard]] std::string control_request(const std::string& socket_path,
                                          const std::string& request_line, int timeout_ms = 5000);

}  // namespace armctl
