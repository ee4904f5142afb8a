// `armctl status|start|stop|release|clear-fault|reload`: the client of the daemon's control socket.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "programs/cli.h"

namespace armctl {

inline constexpr const char* kDefaultControlSocket = "/run/armctl/armctl.sock";

// The daemon's socket: `socket` (--socket), else the socket.path of `config` (--config; a file
// that does not load is a UsageError), else $ARMCTL_SOCKET, else kDefaultControlSocket.
[[nodiscard]] std::string control_socket_path(const std::optional<std::string>& socket,
                                              const std::optional<std::string>& config);

// A stream socket connected to the daemon (the caller closes it); throws with a message naming
// the socket and the likely cause (no daemon, not in its group).
[[nodiscard]] int connect_control_socket(const std::string& socket_path);

// Sends one request line and returns the daemon's one-line JSON reply (throws on I/O errors
// with a message naming the socket).
[[nodiscard]] std::string control_request(const std::string& socket_path,
                                          const std::string& request_line, int timeout_ms = 5000);

// Adds status, start, stop, release, clear-fault and reload to the CLI. Exit status: 0 ok, 1 the
// daemon refused, 2 usage or connection errors.
std::vector<cli::Command> add_client_commands(CLI::App& parent);

}  // namespace armctl
