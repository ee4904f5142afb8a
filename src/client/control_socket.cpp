#include "client/control_socket.h"

#include <sys/socket.h>
#include <sys/un.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include "cli/cli.h"
#include "client/errors.h"
#include "config/config.h"

namespace armctl {

std::string control_socket_path(const std::optional<std::string>& socket,
                                const std::optional<std::string>& config) {
  if (socket) return *socket;
  if (config) {
    const ConfigResult r = load_config(*config);
    if (!r.config) throw UsageError(r.errors.front());
    return r.config->socket.path;
  }
  if (const char* env = std::getenv("ARMCTL_SOCKET")) return env;
  return kDefaultSocket;
}

UniqueFd connect_control_socket(const std::string& socket_path) {
  UniqueFd fd(socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
  if (fd.get() < 0) throw ClientError(std::string("socket: ") + std::strerror(errno));
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (socket_path.size() >= sizeof(addr.sun_path)) {
    throw UsageError(socket_path + ": socket path too long");
  }
  std::strncpy(addr.sun_path, socket_path.c_str(), sizeof(addr.sun_path) - 1);
  if (connect(fd.get(), reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    const int e = errno;
    throw ClientError("cannot connect to " + socket_path + ": " + std::strerror(e) +
                      (e == ENOENT || e == ECONNREFUSED ? " (is armctld running?)"
                       : e == EACCES                    ? " (is this user in the daemon's group?)"
                                                        : ""));
  }
  return fd;
}

}  // namespace armctl
