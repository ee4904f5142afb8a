#include "config/read_as.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <utility>

namespace armctl {

namespace {

thread_local const ReaderIdentity* t_reader = nullptr;

// One descriptor, closed when it goes.
class Fd {
 public:
  explicit Fd(int fd = -1) noexcept : fd_(fd) {}
  ~Fd() { reset(); }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  Fd& operator=(Fd&& other) noexcept {
    if (this != &other) {
      reset();
      fd_ = std::exchange(other.fd_, -1);
    }
    return *this;
  }
  [[nodiscard]] int get() const noexcept { return fd_; }
  int release() noexcept { return std::exchange(fd_, -1); }

 private:
  void reset() noexcept {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  int fd_;
};

// path's components onto the walk's stack, the first one on top ("" and "." dropped: they name
// the directory the walk is in).
void push_components(const std::string& path, std::vector<std::string>& todo) {
  std::vector<std::string> parts;
  for (std::size_t begin = 0; begin <= path.size();) {
    const std::size_t end = std::min(path.find('/', begin), path.size());
    std::string part = path.substr(begin, end - begin);
    if (!part.empty() && part != ".") parts.push_back(std::move(part));
    begin = end + 1;
  }
  todo.insert(todo.end(), parts.rbegin(), parts.rend());
}

int open_root(Fd& dir) {
  dir = Fd(::open("/", O_PATH | O_DIRECTORY | O_CLOEXEC));
  return dir.get() < 0 ? errno : 0;
}

// The target of the symlink open (O_PATH | O_NOFOLLOW) as link: 0, or an errno.
int read_link(int link, std::string& target) {
  char buf[PATH_MAX];
  const ssize_t n = ::readlinkat(link, "", buf, sizeof buf);
  if (n < 0) return errno;
  if (static_cast<std::size_t>(n) == sizeof buf) return ENAMETOOLONG;
  target.assign(buf, static_cast<std::size_t>(n));
  return target.empty() ? ENOENT : 0;
}

// The last component, name in dir, found (O_PATH) as `found`: opened for reading only if it is
// a regular file (a FIFO would block, a device might act), and kept only if what was opened is
// one the reader may read (the name may have been swapped since it was looked up).
OpenedAs open_last(int dir, const std::string& name, const struct stat& found,
                   const ReaderIdentity& reader) {
  OpenedAs out;
  out.st = found;
  if (!S_ISREG(found.st_mode)) return out;
  if (!mode_permits(found, reader, 4)) {
    out.error = EACCES;
    return out;
  }
  Fd fd(::openat(dir, name.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_NOCTTY | O_CLOEXEC));
  if (fd.get() < 0 || ::fstat(fd.get(), &out.st) != 0) {
    out.error = errno;
    return out;
  }
  if (!S_ISREG(out.st.st_mode)) return out;
  if (!mode_permits(out.st, reader, 4)) {
    out.error = EACCES;
    return out;
  }
  out.fd = fd.release();
  return out;
}

}  // namespace

ReadOnBehalfOf::ReadOnBehalfOf(ReaderIdentity reader)
    : reader_(std::move(reader)), outer_(t_reader) {
  t_reader = &reader_;
}

ReadOnBehalfOf::~ReadOnBehalfOf() { t_reader = outer_; }

const ReaderIdentity* reading_on_behalf_of() noexcept { return t_reader; }

bool mode_permits(const struct stat& st, const ReaderIdentity& reader, unsigned want) noexcept {
  unsigned bits = st.st_mode & 07;
  if (st.st_uid == reader.uid) {
    bits = (st.st_mode >> 6) & 07;
  } else if (st.st_gid == reader.gid || std::find(reader.groups.begin(), reader.groups.end(),
                                                  st.st_gid) != reader.groups.end()) {
    bits = (st.st_mode >> 3) & 07;
  }
  return (bits & want) == want;
}

OpenedAs open_as(const std::string& path, const ReaderIdentity& reader) {
  OpenedAs out;
  if (path.empty() || path.front() != '/') {
    out.error = path.empty() ? ENOENT : EACCES;  // a client sends absolute paths
    return out;
  }
  Fd dir;
  if ((out.error = open_root(dir)) != 0) return out;
  std::vector<std::string> todo;
  push_components(path, todo);
  int hops = 0;
  struct stat st {};
  while (!todo.empty()) {
    const std::string name = std::move(todo.back());
    todo.pop_back();
    // A name is looked up in a directory only if the reader may search it.
    if (::fstat(dir.get(), &st) != 0) {
      out.error = errno;
      return out;
    }
    if (!mode_permits(st, reader, 1)) {
      out.error = EACCES;
      return out;
    }
    Fd next(::openat(dir.get(), name.c_str(), O_PATH | O_NOFOLLOW | O_CLOEXEC));
    if (next.get() < 0 || ::fstat(next.get(), &st) != 0) {
      out.error = errno;
      return out;
    }
    if (S_ISLNK(st.st_mode)) {
      // Its target is walked from here (relative) or from the root (absolute), then the rest.
      std::string target;
      if (++hops > kMaxSymlinkHops) {
        out.error = ELOOP;
        return out;
      }
      if ((out.error = read_link(next.get(), target)) != 0) return out;
      if (target.front() == '/' && (out.error = open_root(dir)) != 0) return out;
      push_components(target, todo);
      continue;
    }
    if (todo.empty()) return open_last(dir.get(), name, st, reader);
    if (!S_ISDIR(st.st_mode)) {
      out.error = ENOTDIR;
      return out;
    }
    dir = std::move(next);
  }
  // The path (or the last symlink) named a directory ("/", "/tmp/..").
  if (::fstat(dir.get(), &out.st) != 0) out.error = errno;
  return out;
}

}  // namespace armctl
