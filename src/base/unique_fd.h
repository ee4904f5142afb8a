// A file descriptor that closes itself: the daemon's signalfd, inotify, DMA-latency and client
// sockets, and the client's side of the control socket, so that no return path (an early exit
// at set-up, a reload that re-watches, a refused request) can leak one or close one twice.
#pragma once

#include <unistd.h>

#include <utility>

namespace armctl {

class UniqueFd {
 public:
  UniqueFd() = default;
  explicit UniqueFd(int fd) noexcept : fd_(fd) {}
  UniqueFd(UniqueFd&& o) noexcept : fd_(std::exchange(o.fd_, -1)) {}
  UniqueFd& operator=(UniqueFd&& o) noexcept {
    if (this != &o) reset(std::exchange(o.fd_, -1));
    return *this;
  }
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;
  ~UniqueFd() { reset(); }

  // -1 when empty; poll() ignores a negative descriptor.
  [[nodiscard]] int get() const noexcept { return fd_; }
  [[nodiscard]] bool valid() const noexcept { return fd_ >= 0; }
  // Gives up the descriptor without closing it (-1 when empty).
  [[nodiscard]] int release() noexcept { return std::exchange(fd_, -1); }
  // Closes the one held (if any) and holds fd.
  void reset(int fd = -1) noexcept {
    if (fd_ >= 0) ::close(fd_);
    fd_ = fd;
  }

 private:
  int fd_ = -1;
};

}  // namespace armctl
