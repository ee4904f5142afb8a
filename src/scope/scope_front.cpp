#include "scope/scope_front.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <utility>

namespace armctl::scope {

namespace {

HeadCheck refusal(int status, std::string why) {
  HeadCheck h;
  h.verdict = HeadCheck::Verdict::kRefused;
  h.status = status;
  h.why = std::move(why);
  return h;
}

bool same_name(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) ==
                  std::tolower(static_cast<unsigned char>(y));
         });
}

std::string_view trimmed(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

// The length of the head (through its blank line), or npos while it has not ended.
std::size_t head_length(std::string_view received) {
  const std::size_t crlf = received.find("\n\r\n");
  const std::size_t lf = received.find("\n\n");
  if (crlf == std::string_view::npos && lf == std::string_view::npos) return std::string_view::npos;
  return crlf < lf ? crlf + 3 : lf + 2;
}

const char* reason_phrase(int status) {
  switch (status) {
    case 400:
      return "Bad Request";
    case 408:
      return "Request Timeout";
    case 413:
      return "Payload Too Large";
    case 431:
      return "Request Header Fields Too Large";
    case 501:
      return "Not Implemented";
    case 503:
      return "Service Unavailable";
    default:
      return "Error";
  }
}

// A whole reply the front makes itself (a request refused before any worker saw it).
std::string error_reply(int status, const std::string& why) {
  std::string escaped;
  for (const char c : why) {
    if (c == '"' || c == '\\') escaped += '\\';
    if (static_cast<unsigned char>(c) >= 0x20) escaped += c;
  }
  const std::string body = "{\"ok\":false,\"error\":\"" + escaped + "\"}";
  return "HTTP/1.1 " + std::to_string(status) + " " + reason_phrase(status) +
         "\r\nContent-Type: application/json\r\nCache-Control: no-store\r\nContent-Length: " +
         std::to_string(body.size()) + "\r\nConnection: close\r\n\r\n" + body;
}

// An address as /proc/net/tcp{,6} prints it: the address's 32-bit words in host order, then
// the port, in upper-case hexadecimal.
std::string proc_net_address(const sockaddr_storage& a) {
  char text[64];
  if (a.ss_family == AF_INET) {
    const auto& v4 = reinterpret_cast<const sockaddr_in&>(a);
    std::snprintf(text, sizeof text, "%08X:%04X", v4.sin_addr.s_addr, ntohs(v4.sin_port));
  } else {
    const auto& v6 = reinterpret_cast<const sockaddr_in6&>(a);
    std::uint32_t w[4];
    std::memcpy(w, &v6.sin6_addr, sizeof w);
    std::snprintf(text, sizeof text, "%08X%08X%08X%08X:%04X", w[0], w[1], w[2], w[3],
                  ntohs(v6.sin6_port));
  }
  return text;
}

bool loopback(const sockaddr_storage& a) {
  if (a.ss_family == AF_INET) {
    return (ntohl(reinterpret_cast<const sockaddr_in&>(a).sin_addr.s_addr) >> 24) == 127;
  }
  const in6_addr& v6 = reinterpret_cast<const sockaddr_in6&>(a).sin6_addr;
  return IN6_IS_ADDR_LOOPBACK(&v6) || (IN6_IS_ADDR_V4MAPPED(&v6) && v6.s6_addr[12] == 127);
}

// The owner of the socket whose local end is peer and remote end is us ("" if not found).
std::string socket_owner(const sockaddr_storage& peer, const sockaddr_storage& us) {
  std::ifstream table(peer.ss_family == AF_INET ? "/proc/net/tcp" : "/proc/net/tcp6");
  const std::string local = proc_net_address(peer), remote = proc_net_address(us);
  std::string line;
  while (std::getline(table, line)) {
    std::istringstream fields(line);
    std::string sl, l, r, st, queues, timer, retransmits, uid;
    if (fields >> sl >> l >> r >> st >> queues >> timer >> retransmits >> uid && l == local &&
        r == remote) {
      return uid;
    }
  }
  return "";
}

std::string address_text(const sockaddr_storage& a, int& port) {
  char text[INET6_ADDRSTRLEN] = "?";
  if (a.ss_family == AF_INET) {
    const auto& v4 = reinterpret_cast<const sockaddr_in&>(a);
    inet_ntop(AF_INET, &v4.sin_addr, text, sizeof text);
    port = ntohs(v4.sin_port);
  } else if (a.ss_family == AF_INET6) {
    const auto& v6 = reinterpret_cast<const sockaddr_in6&>(a);
    inet_ntop(AF_INET6, &v6.sin6_addr, text, sizeof text);
    port = ntohs(v6.sin6_port);
  }
  return text;
}

}  // namespace

HeadCheck check_head(std::string_view received, const FrontLimits& limits) {
  const std::size_t head = head_length(received);
  if (head == std::string_view::npos ? received.size() > limits.max_head_bytes
                                     : head > limits.max_head_bytes) {
    return refusal(
        431, "the request's head is over " + std::to_string(limits.max_head_bytes) + " bytes");
  }
  if (head == std::string_view::npos) return {};
  std::size_t hosts = 0, lengths = 0, body = 0;
  std::string_view rest = received.substr(0, head);
  rest.remove_prefix(std::min(rest.size(), rest.find('\n') + 1));  // the request line
  for (std::size_t nl = rest.find('\n'); nl != std::string_view::npos; nl = rest.find('\n')) {
    const std::string_view line = rest.substr(0, nl);
    rest.remove_prefix(nl + 1);
    const std::size_t colon = line.find(':');
    if (colon == std::string_view::npos) continue;  // the blank line (cpp-httplib judges others)
    const std::string_view name = trimmed(line.substr(0, colon));
    const std::string_view value = trimmed(line.substr(colon + 1));
    if (same_name(name, "Transfer-Encoding")) {
      return refusal(501, "Transfer-Encoding is not accepted; send a Content-Length");
    }
    if (same_name(name, "Host")) ++hosts;
    if (!same_name(name, "Content-Length")) continue;
    ++lengths;
    const bool digits = !value.empty() && value.size() <= 12 &&
                        std::all_of(value.begin(), value.end(),
                                    [](unsigned char c) { return std::isdigit(c) != 0; });
    if (!digits) return refusal(400, "Content-Length: expected a decimal number of bytes");
    body = std::stoull(std::string(value));
    if (body > limits.max_body_bytes) {
      return refusal(
          413, "the request's body is over " + std::to_string(limits.max_body_bytes) + " bytes");
    }
  }
  if (hosts > 1) return refusal(400, "more than one Host header");
  if (lengths > 1) return refusal(400, "more than one Content-Length header");
  if (received.size() < head + body) return {};
  HeadCheck h;
  h.verdict = HeadCheck::Verdict::kComplete;
  h.request_bytes = head + body;
  return h;
}

Admission admit_connection(const std::vector<ConnectionView>& open, const std::string& peer,
                           const FrontLimits& limits) {
  Admission a;
  std::vector<bool> gone(open.size(), false);
  std::map<std::string, std::size_t> per_peer;
  for (const ConnectionView& c : open) ++per_peer[c.peer];
  // The oldest connection still reading whose peer passes `of`; npos if none.
  const auto oldest_reading = [&](const auto& of) {
    std::size_t best = std::string::npos;
    for (std::size_t i = 0; i < open.size(); ++i) {
      if (gone[i] || !open[i].reading || !of(open[i].peer)) continue;
      if (best == std::string::npos || open[i].accepted < open[best].accepted) best = i;
    }
    return best;
  };
  const auto evict = [&](std::size_t i) {
    gone[i] = true;
    --per_peer[open[i].peer];
    a.evict.push_back(i);
  };
  if (per_peer[peer] >= limits.max_per_peer) {
    const std::size_t i = oldest_reading([&](const std::string& p) { return p == peer; });
    if (i == std::string::npos) return {};
    evict(i);
  }
  if (open.size() - a.evict.size() >= limits.max_connections) {
    const auto largest =
        std::max_element(per_peer.begin(), per_peer.end(),
                         [](const auto& x, const auto& y) { return x.second < y.second; });
    std::size_t i = oldest_reading([&](const std::string& p) { return p == largest->first; });
    if (i == std::string::npos) i = oldest_reading([](const std::string&) { return true; });
    if (i == std::string::npos) return {};
    evict(i);
  }
  a.admit = true;
  return a;
}

bool front_overdue(bool reading, FrontClock::time_point accepted,
                   FrontClock::time_point reply_began, FrontClock::time_point now,
                   const FrontLimits& limits) {
  return reading
             ? now - accepted > limits.request_deadline
             : reply_began != FrontClock::time_point{} && now - reply_began > limits.reply_deadline;
}

std::string front_peer_key(int connected_fd) {
  sockaddr_storage peer{}, us{};
  socklen_t peer_len = sizeof peer, us_len = sizeof us;
  if (getpeername(connected_fd, reinterpret_cast<sockaddr*>(&peer), &peer_len) != 0 ||
      getsockname(connected_fd, reinterpret_cast<sockaddr*>(&us), &us_len) != 0) {
    return "unknown";
  }
  if (loopback(peer)) {
    if (const std::string uid = socket_owner(peer, us); !uid.empty()) return "uid:" + uid;
  }
  int port = 0;
  return "ip:" + address_text(peer, port);
}

Front::Front(const FrontLimits& limits, FrontAnswer answer)
    : limits_(limits),
      answer_(std::move(answer)),
      wake_fd_(eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)) {}

Front::~Front() {
  stop();
  for (auto& [id, c] : connections_) ::close(c.fd);
  if (listen_fd_ >= 0) ::close(listen_fd_);
  if (wake_fd_ >= 0) ::close(wake_fd_);
}

int Front::bind(const std::string& host, int port) {
  addrinfo hints{};
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_NUMERICSERV;
  addrinfo* found = nullptr;
  if (getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &found) != 0 || !found) {
    errno = EADDRNOTAVAIL;
    return -1;
  }
  const int fd = socket(found->ai_family, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  const int yes = 1;
  const bool ok = fd >= 0 && setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes) == 0 &&
                  ::bind(fd, found->ai_addr, found->ai_addrlen) == 0 && listen(fd, 128) == 0;
  freeaddrinfo(found);
  sockaddr_storage bound{};
  socklen_t len = sizeof bound;
  if (!ok || getsockname(fd, reinterpret_cast<sockaddr*>(&bound), &len) != 0) {
    const int error = errno;
    if (fd >= 0) ::close(fd);
    errno = error;
    return -1;
  }
  listen_fd_ = fd;
  int bound_port = 0;
  (void)address_text(bound, bound_port);
  return bound_port;
}

void Front::wake() const {
  const std::uint64_t one = 1;
  (void)!::write(wake_fd_, &one, sizeof one);
}

void Front::stop() {
  {
    const std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  work_.notify_all();
  wake();
}

void Front::serve() {
  for (std::size_t i = 0; i < limits_.workers; ++i) workers_.emplace_back([this] { worker(); });
  std::vector<pollfd> fds;
  std::vector<std::uint64_t> ids;
  for (;;) {
    {
      const std::lock_guard lock(mutex_);
      if (stopping_) break;
    }
    fds.assign({{wake_fd_, POLLIN, 0}, {listen_fd_, POLLIN, 0}});
    ids.clear();
    for (const auto& [id, c] : connections_) {
      const auto events = static_cast<short>(c.phase == Phase::kReading    ? POLLIN
                                             : c.phase == Phase::kReplying ? POLLOUT
                                                                           : 0);
      fds.push_back({events != 0 ? c.fd : -1, events, 0});
      ids.push_back(id);
    }
    (void)poll(fds.data(), fds.size(), 100);
    std::uint64_t wakes = 0;
    if (fds[0].revents & POLLIN) (void)!::read(wake_fd_, &wakes, sizeof wakes);
    take_answers();
    for (std::size_t i = 0; i < ids.size(); ++i) {
      const auto it = connections_.find(ids[i]);
      const short revents = fds[i + 2].revents;
      if (it == connections_.end() || revents == 0) continue;
      Connection& c = it->second;
      if (c.phase == Phase::kReading) read_from(ids[i], c);
      if (c.phase == Phase::kReplying && (revents & (POLLOUT | POLLERR | POLLHUP))) write_to(c);
      if (c.fd < 0) connections_.erase(it);
    }
    const FrontClock::time_point now = FrontClock::now();
    if (fds[1].revents & POLLIN) accept_new(now);
    expire(now);
  }
  for (std::thread& t : workers_) t.join();
  workers_.clear();
}

void Front::accept_new(FrontClock::time_point now) {
  for (std::size_t n = 0; n < limits_.accepts_per_round; ++n) {
    sockaddr_storage peer{};
    socklen_t len = sizeof peer;
    const int fd =
        accept4(listen_fd_, reinterpret_cast<sockaddr*>(&peer), &len, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) return;
    Connection c;
    c.fd = fd;
    c.peer = front_peer_key(fd);
    c.ip = address_text(peer, c.port);
    c.accepted = now;
    std::vector<ConnectionView> views;
    std::vector<std::uint64_t> ids;
    for (const auto& [id, open] : connections_) {
      views.push_back({open.peer, open.phase == Phase::kReading, open.accepted});
      ids.push_back(id);
    }
    const Admission a = admit_connection(views, c.peer, limits_);
    for (const std::size_t i : a.evict) close_connection(ids[i]);
    if (!a.admit) {
      const std::string busy = error_reply(503, "too many connections from this user; try again");
      (void)send(fd, busy.data(), busy.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
      ::close(fd);
      continue;
    }
    connections_.emplace(next_id_++, std::move(c));
  }
}

void Front::read_from(std::uint64_t id, Connection& c) {
  char buf[8192];
  for (int reads = 0; reads < 8; ++reads) {
    const ssize_t n = recv(c.fd, buf, sizeof buf, MSG_DONTWAIT);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return;
    if (n <= 0) {  // gone before its request was whole
      ::close(c.fd);
      c.fd = -1;
      return;
    }
    c.in.append(buf, static_cast<std::size_t>(n));
    const HeadCheck h = check_head(c.in, limits_);
    if (h.verdict == HeadCheck::Verdict::kRefused) {
      reply_now(c, error_reply(h.status, h.why));
      return;
    }
    if (h.verdict == HeadCheck::Verdict::kComplete) {
      c.in.resize(h.request_bytes);
      c.phase = Phase::kWorking;
      {
        const std::lock_guard lock(mutex_);
        jobs_.push_back({id, std::move(c.in), c.ip, c.port});
      }
      c.in.clear();
      work_.notify_one();
      return;
    }
  }
}

void Front::reply_now(Connection& c, std::string reply) {
  c.in.clear();
  c.in.shrink_to_fit();
  c.out = std::move(reply);
  c.sent = 0;
  c.phase = Phase::kReplying;
  c.reply_began = FrontClock::now();
}

void Front::write_to(Connection& c) {
  while (c.sent < c.out.size()) {
    const ssize_t n =
        send(c.fd, c.out.data() + c.sent, c.out.size() - c.sent, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n > 0) {
      c.sent += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return;
    break;
  }
  // All of it, or the connection broke: done (the peer reads the reply to its end, then EOF).
  (void)shutdown(c.fd, SHUT_WR);
  ::close(c.fd);
  c.fd = -1;
}

void Front::take_answers() {
  std::vector<std::pair<std::uint64_t, std::string>> answers;
  {
    const std::lock_guard lock(mutex_);
    answers.swap(answers_);
  }
  for (auto& [id, reply] : answers) {
    const auto it = connections_.find(id);
    if (it != connections_.end() && it->second.phase == Phase::kWorking) {
      reply_now(it->second, std::move(reply));
    }
  }
}

void Front::expire(FrontClock::time_point now) {
  std::vector<std::uint64_t> overdue;
  for (const auto& [id, c] : connections_) {
    if (front_overdue(c.phase == Phase::kReading, c.accepted, c.reply_began, now, limits_)) {
      overdue.push_back(id);
    }
  }
  for (const std::uint64_t id : overdue) close_connection(id);
}

void Front::close_connection(std::uint64_t id) {
  const auto it = connections_.find(id);
  if (it == connections_.end()) return;
  ::close(it->second.fd);
  connections_.erase(it);
}

void Front::worker() {
  for (;;) {
    Job job;
    {
      std::unique_lock lock(mutex_);
      work_.wait(lock, [&] { return stopping_ || !jobs_.empty(); });
      if (stopping_) return;
      job = std::move(jobs_.front());
      jobs_.pop_front();
    }
    std::string reply;
    try {
      reply = answer_(job.request, job.ip, job.port);
    } catch (const std::exception& e) {
      reply = error_reply(500, e.what());
    }
    {
      const std::lock_guard lock(mutex_);
      answers_.emplace_back(job.id, std::move(reply));
    }
    wake();
  }
}

}  // namespace armctl::scope
