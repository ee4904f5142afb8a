#include "cli/socket_flags.h"

#include "cli/cli.h"

namespace armctl::cli {

void socket_flags(CLI::App& app, std::optional<std::string>& socket,
                  std::optional<std::string>& config) {
  text(app, "--socket", socket,
       "the daemon's socket (default: --config's socket.path, else $ARMCTL_SOCKET, else " +
           std::string(kDefaultSocket) + ")",
       "PATH");
  text(app, "--config", config, "take the socket path from this file", "FILE");
}

}  // namespace armctl::cli
