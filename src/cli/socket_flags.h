// Where a client of the daemon finds its control socket: --socket PATH, else the socket.path
// of --config FILE, else $ARMCTL_SOCKET, else kDefaultSocket. The flags are defined here once
// for every client command (status, start, ..., stream, scope).
#pragma once

#include <optional>
#include <string>

namespace CLI {
class App;
}

namespace armctl {

inline constexpr const char* kDefaultSocket = "/run/armctl/armctl.sock";

namespace cli {

// Adds --socket PATH into socket and --config FILE into config to app.
void socket_flags(CLI::App& app, std::optional<std::string>& socket,
                  std::optional<std::string>& config);

}  // namespace cli
}  // namespace armctl
