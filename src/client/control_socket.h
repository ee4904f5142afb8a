// Which control socket a client talks to, and connecting to it (control_client.h talks over it).
#pragma once

#include <optional>
#include <string>

#include "base/unique_fd.h"
#include "cli/socket_flags.h"

namespace armctl {

// The socket a command talks to: socket, else the socket.path of the configuration file config
// (a file that does not load is a UsageError), else $ARMCTL_SOCKET, else kDefaultSocket.
[[nodiscard]] std::string control_socket_path(const std::optional<std::string>& socket,
                                              const std::optional<std::string>& config);

// A connected stream socket to the daemon; throws ClientError naming the socket and the
// likely cause (no daemon, not in its group), or UsageError for a path too long for sun_path.
[[nodiscard]] UniqueFd connect_control_socket(const std::string& socket_path);

}  // namespace armctl
