// Which control socket a client talks to, and connecting to it (control_client.h talks over it).
#pragma once

#include <optional>
#include <string>

#include "base/unique_fd.h"

namespace CLI {
class App;
}  // namespace CLI

namespace armctl {

inline constexpr const char* kDefaultSocket = "/run/armctl/armctl.sock";

// The socket a command talks to: socket, else the socket.path of the configuration file config
// (a file that does not load is a UsageError), else $ARMCTL_SOCKET, else kDefaultSocket.
[[nodiscard]] std::string control_socket_path(const std::optional<std::string>& socket,
                                              const std::optional<std::string>& config);

// A client's --socket and --config flags, the two control_socket_path reads.
void add_socket_flags(CLI::App& app, std::optional<std::string>& socket,
                      std::optional<std::string>& config);

// A connected stream socket to the daemon; throws std::runtime_error naming the socket and the
// likely cause (no daemon, not in its group), or UsageError for a path too long for sun_path.
[[nodiscard]] UniqueFd connect_control_socket(const std::string& socket_path);

}  // namespace armctl
