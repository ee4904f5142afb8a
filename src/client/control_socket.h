// The client's side of the daemon's control socket, shared by the one-shot commands (status,
// start, ...) and the stream: which socket, connecting to it, one request line.
#pragma once

#include <optional>
#include <string>

#include "base/unique_fd.h"

namespace armctl {

inline constexpr const char* kDefaultSocket = "/run/armctl/armctl.sock";

// The socket a command talks to: socket, else the socket.path of the configuration file config
// (a file that does not load is a UsageError), else $ARMCTL_SOCKET, else kDefaultSocket.
[[nodiscard]] std::string control_socket_path(const std::optional<std::string>& socket,
                                              const std::optional<std::string>& config);

// A connected stream socket to the daemon; throws ClientError naming the socket and the
// likely cause (no daemon, not in its group), or UsageError for a path too long for sun_path.
[[nodiscard]] UniqueFd connect_control_socket(const std::string& socket_path);

// Sends request_line and its newline, whole; throws ClientError naming the socket.
void send_request_line(int fd, const std::string& socket_path, const std::string& request_line);

// Sends one request line and returns the daemon's one-line JSON reply (throws on I/O errors
// with a message naming the socket).
[[nodiscard]] std::string control_request(const std::string& socket_path,
                                          const std::string& request_line, int timeout_ms = 5000);

}  // namespace armctl
