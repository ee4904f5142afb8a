#include "client/control_socket.h"

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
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

void send_request_line(int fd, const std::string& socket_path, const std::string& request_line) {
  const std::string line = request_line + "\n";
  if (send(fd, line.data(), line.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(line.size())) {
    throw ClientError("send to " + socket_path + ": " + std::strerror(errno));
  }
}

std::string control_request(const std::string& socket_path, const std::string& request_line,
                            int timeout_ms) {
  const UniqueFd fd = connect_control_socket(socket_path);
  send_request_line(fd.get(), socket_path, request_line);
  std::string reply;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  char buf[4096];
  while (reply.find('\n') == std::string::npos) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          deadline - std::chrono::steady_clock::now())
                          .count();
    pollfd p{fd.get(), POLLIN, 0};
    if (left <= 0 || poll(&p, 1, static_cast<int>(left)) <= 0) {
      throw ClientError(socket_path + ": no reply from armctld within " +
                        std::to_string(timeout_ms) + " ms");
    }
    const ssize_t n = recv(fd.get(), buf, sizeof buf, 0);
    if (n <= 0) break;
    reply.append(buf, static_cast<std::size_t>(n));
  }
  const auto nl = reply.find('\n');
  if (nl == std::string::npos) throw ClientError(socket_path + ": connection closed");
  return reply.substr(0, nl);
}

}  // namespace armctl
