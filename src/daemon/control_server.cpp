#include "daemon/control_server.h"

#include <fcntl.h>
#include <grp.h>
#include <spdlog/spdlog.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "config/input_file.h"

namespace armctl {

namespace {

std::string errno_text(int e) { return std::strerror(e); }

// What is at a path that is not a socket, for the refusal.
std::string what_is(const struct stat& st) {
  return S_ISLNK(st.st_mode) ? "a symbolic link" : file_kind(st.st_mode);
}

bool alive_socket(const sockaddr_un& addr) {
  const int probe = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (probe < 0) return false;
  const bool alive = connect(probe, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0;
  ::close(probe);
  return alive;
}

// The socket's address; "" or why the path cannot be one. name: "socket.path X".
std::string socket_address(const std::string& path, const std::string& name, sockaddr_un& addr) {
  if (path.empty() || path.find('\0') != std::string::npos) {
    return name + ": expected a path without NUL bytes";
  }
  addr = sockaddr_un{};
  addr.sun_family = AF_UNIX;
  if (path.size() >= sizeof addr.sun_path) {
    return name + ": longer than " + std::to_string(sizeof addr.sun_path - 1) + " bytes";
  }
  std::memcpy(addr.sun_path, path.c_str(), path.size());
  return "";
}

// One daemon per socket: the lock is held for the process's life (the file stays; removing
// a lock file that another process may be opening would let two daemons hold "the" lock).
// lock: the lock file, open even when it fails (the caller closes it). "" or the refusal.
std::string take_lock(const std::string& lock_path, const std::string& name, UniqueFd& lock) {
  lock.reset(
      ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK, 0600));
  const int lock_fd = lock.get();
  struct stat lst {};
  if (lock_fd < 0 || fstat(lock_fd, &lst) != 0 || !S_ISREG(lst.st_mode)) {
    return name + ": cannot use the lock file " + printable(lock_path) + ": " +
           (lock_fd < 0 ? errno_text(errno) : std::string("not a regular file"));
  }
  if (flock(lock_fd, LOCK_EX | LOCK_NB) != 0) {
    char pid[32] = {};
    const ssize_t n = pread(lock_fd, pid, sizeof pid - 1, 0);
    std::string holder = n > 0 ? std::string(pid, static_cast<std::size_t>(n)) : "?";
    while (!holder.empty() && (holder.back() == '\n' || holder.back() == ' ')) holder.pop_back();
    return name + ": another armctld (PID " + printable(holder) + ") is running (it holds " +
           printable(lock_path) + ")";
  }
  const std::string pid = std::to_string(getpid()) + "\n";
  if (ftruncate(lock_fd, 0) != 0 || pwrite(lock_fd, pid.data(), pid.size(), 0) < 0) {
    spdlog::warn("{}: cannot write this PID into the lock file: {}", name, errno_text(errno));
  }
  return "";
}

// A stale socket (a crash's) is removed; the caller holds the lock, so no live armctld owns it.
// Anything else is somebody's file, never deleted. "" or the refusal.
std::string clear_stale_socket(const std::string& path, const std::string& name,
                               const sockaddr_un& addr) {
  struct stat st {};
  if (lstat(path.c_str(), &st) == 0) {
    if (!S_ISSOCK(st.st_mode)) {
      return name + " is " + what_is(st) + ", not a socket; refusing to replace it";
    }
    if (alive_socket(addr)) return name + ": another process is listening there";
    if (unlink(path.c_str()) != 0) {
      return name + ": cannot remove the stale socket: " + errno_text(errno);
    }
  } else if (errno != ENOENT) {
    return name + ": " + errno_text(errno);
  }
  return "";
}

// bind(2) creates the file with 0777 & ~umask: under 0177 it is 0600 whatever the caller's
// umask (it gets its group and mode after). The supervisor is the only thread that creates
// files at this point. "" or why not.
std::string bind_private(int fd, const sockaddr_un& addr, const std::string& name) {
  const mode_t old_umask = umask(0177);
  const int bound = bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr);
  const int bind_errno = errno;
  umask(old_umask);
  if (bound != 0) return name + ": cannot listen: " + errno_text(bind_errno);
  return "";
}

// The socket's group, then its mode: it is never more open than socket.mode. "" or why not.
std::string set_group_and_mode(const SocketConfig& s, const std::string& name) {
  if (!s.group.empty()) {
    group entry{};
    group* g = nullptr;
    std::vector<char> buf(16384);
    const int lookup = getgrnam_r(s.group.c_str(), &entry, buf.data(), buf.size(), &g);
    if (!g || chown(s.path.c_str(), static_cast<uid_t>(-1), g->gr_gid) != 0) {
      return "socket.group " + printable(s.group) + ": cannot give the socket to this group: " +
             (g ? errno_text(errno) : (lookup != 0 ? errno_text(lookup) : "no such group"));
    }
  }
  if (chmod(s.path.c_str(), s.mode) != 0) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", s.mode);
    return name + ": chmod " + mode + ": " + errno_text(errno);
  }
  return "";
}

}  // namespace

ControlServer::~ControlServer() { close(); }

bool ControlServer::open(const SocketConfig& s, std::string& error) {
  path_ = s.path;
  const std::string name = "socket.path " + printable(s.path);
  sockaddr_un addr{};
  if (std::string why = socket_address(s.path, name, addr); !why.empty()) {
    error = std::move(why);
    return false;
  }
  // Each step after the lock: on a refusal, close() undoes what the steps before it made.
  const auto failed = [&](std::string why) {
    if (why.empty()) return false;
    error = std::move(why);
    close();
    return true;
  };
  if (failed(take_lock(s.path + ".lock", name, lock_fd_))) return false;
  if (failed(clear_stale_socket(s.path, name, addr))) return false;
  listen_fd_.reset(socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0));
  if (!listen_fd_.valid() && failed(name + ": socket: " + errno_text(errno))) return false;
  if (failed(bind_private(listen_fd_.get(), addr, name))) return false;
  // The file this server made, so that close() removes that one and no other.
  if (struct stat st{}; lstat(s.path.c_str(), &st) == 0) {
    socket_dev_ = st.st_dev;
    socket_ino_ = st.st_ino;
  }
  if (failed(set_group_and_mode(s, name))) return false;
  if (listen(listen_fd_.get(), 64) != 0 && failed(name + ": listen: " + errno_text(errno)))
    return false;
  return true;
}

void ControlServer::close() {
  clients_.clear();
  if (listen_fd_.valid()) {
    listen_fd_.reset();
    // Only the file this server made: a second daemon's socket at the same path is not ours.
    struct stat st {};
    if (lstat(path_.c_str(), &st) == 0 && S_ISSOCK(st.st_mode) && st.st_dev == socket_dev_ &&
        st.st_ino == socket_ino_) {
      unlink(path_.c_str());
    }
  }
  lock_fd_.reset();
}

bool ControlServer::wants_input(const Client& c) const noexcept {
  return c.fd.valid() && !c.peer_done && c.queued.size() < limits_.max_queued_requests &&
         c.out.size() < limits_.max_pending_output / 2;
}

void ControlServer::add_pollfds(std::vector<pollfd>& fds) const {
  fds.push_back({listen_fd_.get(), POLLIN, 0});
  for (const Client& c : clients_) {
    const short events =
        static_cast<short>((wants_input(c) ? POLLIN : 0) | (c.out.empty() ? 0 : POLLOUT));
    fds.push_back({c.fd.get(), events, 0});
  }
}

bool ControlServer::has_queued_work() const noexcept {
  return std::any_of(clients_.begin(), clients_.end(), [this](const Client& c) {
    return c.fd.valid() && !c.queued.empty() && c.out.size() < limits_.max_pending_output;
  });
}

void ControlServer::drop(Client& c, const std::string& why) {
  if (!c.fd.valid()) return;
  if (!why.empty()) {
    const std::string msg = error_response(why) + "\n";
    (void)send(c.fd.get(), msg.data(), msg.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
  }
  c.fd.reset();
  ++dropped_;
}

void ControlServer::read_from(Client& c, Clock::time_point now) {
  char buf[4096];
  std::vector<RequestFramer::Item> items;
  // A few reads at most, and none once enough is queued: the rest stays in the kernel's
  // buffer, and the sender blocks there, not us.
  for (int reads = 0; reads < 4 && wants_input(c); ++reads) {
    const ssize_t n = recv(c.fd.get(), buf, sizeof buf, MSG_DONTWAIT);
    if (n > 0) {
      const bool had_partial = c.framer.pending_bytes() > 0;
      items.clear();
      c.framer.feed({buf, static_cast<std::size_t>(n)}, items);
      for (RequestFramer::Item& item : items) c.queued.push_back(std::move(item));
      c.last_input = now;
      if (c.framer.pending_bytes() == 0) {
        c.partial_since = {};
      } else if (!had_partial || !items.empty()) {
        c.partial_since = now;  // a new unfinished line began in this chunk
      }
      continue;
    }
    if (n == 0) {
      // The client shut its side down (`socat`, `nc -N`): what it sent is still answered.
      c.peer_done = true;
    } else if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
      drop(c, "");
    }
    return;
  }
}

void ControlServer::accept_clients(Clock::time_point now) {
  for (int accepted = 0; accepted < 64; ++accepted) {
    // Null address and length: the peer's address is not wanted (accept(2) allows this).
    // cppcheck-suppress nullPointer
    const int fd = accept4(listen_fd_.get(), nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) return;
    Client c;
    c.fd.reset(fd);
    c.last_input = now;
    c.output_since = now;
    ucred cred{};
    socklen_t len = sizeof cred;
    if (getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &cred, &len) == 0) {
      c.peer = {cred.pid, cred.uid, cred.gid};
    } else {
      c.peer = {0, static_cast<uid_t>(-1), static_cast<gid_t>(-1)};  // nobody: may read nothing
    }
    if (clients_.size() >= limits_.max_clients) {
      // Full: the client quiet the longest makes room, so a `stop` always gets in.
      const auto oldest = std::min_element(
          clients_.begin(), clients_.end(),
          [](const Client& a, const Client& b) { return a.last_input < b.last_input; });
      spdlog::warn("control socket: {} clients; dropping the one quiet longest (PID {})",
                   clients_.size(), oldest->peer.pid);
      drop(*oldest,
           "the daemon has too many clients; this connection, quiet the longest, was closed "
           "to make room");
      clients_.erase(oldest);
    }
    clients_.push_back(std::move(c));
  }
}

bool ControlServer::try_hand_over(Client& c, const Request& r, const HandOver& hand_over) {
  const std::optional<std::string> refusal =
      hand_over ? hand_over(c.fd.get(), c.peer, r, c.out)
                : std::string("subscribe is not served on this socket");
  if (refusal) {
    c.out += error_response(*refusal) + "\n";
    spdlog::warn("control socket: subscribe refused: {} (PID {})", printable(*refusal), c.peer.pid);
    return false;
  }
  spdlog::info("control socket: a telemetry stream for PID {}", c.peer.pid);
  // The descriptor is the stream's now: forgotten here, not closed; what the client pipelined
  // after its subscribe is never answered (the connection carries the stream only).
  (void)c.fd.release();
  c.queued.clear();
  ++handed_over_;
  return true;
}

void ControlServer::answer(const Handler& handle, const HandOver& hand_over) {
  const Clock::time_point deadline = Clock::now() + limits_.work_budget;
  bool any = true;
  while (any) {
    any = false;
    const std::size_t n = clients_.size();
    for (std::size_t j = 0; j < n; ++j) {
      const std::size_t idx = (next_turn_ + j) % n;
      Client& c = clients_[idx];
      if (!c.fd.valid() || c.queued.empty() || c.out.size() >= limits_.max_pending_output) continue;
      const RequestFramer::Item item = std::move(c.queued.front());
      c.queued.pop_front();
      any = true;
      if (item.oversize) {
        c.out +=
            error_response("request longer than " + std::to_string(kMaxRequestBytes) + " bytes") +
            "\n";
        spdlog::warn("control socket: oversized request dropped (PID {})", c.peer.pid);
      } else {
        std::string err;
        const std::optional<Request> req = parse_request(item.line, err);
        if (req && req->command == RequestCommand::kSubscribe) {
          (void)try_hand_over(c, *req, hand_over);
        } else {
          c.out += (req ? handle(*req, c.peer) : error_response(err)) + "\n";
        }
        if (!req) spdlog::warn("control socket: bad request: {}", printable(err));
      }
      if (Clock::now() >= deadline) {
        next_turn_ = idx + 1;  // the next wake-up goes on with the next client
        return;
      }
    }
  }
}

void ControlServer::write_to(Client& c, Clock::time_point now) {
  if (!c.fd.valid() || c.out.empty()) {
    c.output_since = now;
    return;
  }
  const ssize_t n = send(c.fd.get(), c.out.data(), c.out.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
  if (n > 0) {
    c.out.erase(0, static_cast<std::size_t>(n));
    c.output_since = now;
  }
  // A broken connection, or a client that does not read its replies (it cannot hold the
  // daemon): dropped.
  const bool broken = n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR;
  if (broken || c.out.size() > limits_.max_pending_output) drop(c, "");
}

void ControlServer::expire(Client& c, Clock::time_point now) {
  if (!c.fd.valid()) return;
  if (c.partial_since != Clock::time_point{} && now - c.partial_since > limits_.partial_deadline) {
    spdlog::warn("control socket: a request unfinished after {} ms; closing (PID {})",
                 limits_.partial_deadline.count(), c.peer.pid);
    drop(c, "request not finished within " + std::to_string(limits_.partial_deadline.count()) +
                " ms (a request is one line ending in \\n); closing");
  } else if (!c.out.empty() && now - c.output_since > limits_.stalled_reader_timeout) {
    spdlog::warn("control socket: a client took none of its replies for {} ms; closing (PID {})",
                 limits_.stalled_reader_timeout.count(), c.peer.pid);
    drop(c, "");
  } else if (c.queued.empty() && c.out.empty() && now - c.last_input > limits_.idle_timeout) {
    drop(c, "idle for " + std::to_string(limits_.idle_timeout.count()) + " ms; closing");
  } else if (c.peer_done && c.queued.empty() && c.out.empty()) {
    c.fd.reset();
  }
}

void ControlServer::service(const std::vector<pollfd>& fds, std::size_t first,
                            const Handler& handle, const HandOver& hand_over) {
  const Clock::time_point now = Clock::now();
  // The clients as they were when add_pollfds() ran: fds[first + 1 + i] is clients_[i].
  for (std::size_t i = 0; i < clients_.size() && first + 1 + i < fds.size(); ++i) {
    Client& c = clients_[i];
    const short rev = fds[first + 1 + i].revents;
    if (rev & POLLIN) read_from(c, now);
    if ((rev & (POLLHUP | POLLERR)) && !(rev & POLLIN)) c.peer_done = true;
    if (rev & POLLNVAL) drop(c, "");
  }
  if (first < fds.size() && (fds[first].revents & POLLIN)) accept_clients(now);
  answer(handle, hand_over);
  for (Client& c : clients_) {
    write_to(c, now);
    expire(c, now);
  }
  std::erase_if(clients_, [](const Client& c) { return !c.fd.valid(); });
  if (!clients_.empty()) {
    next_turn_ %= clients_.size();
  } else {
    next_turn_ = 0;
  }
}

}  // namespace armctl
