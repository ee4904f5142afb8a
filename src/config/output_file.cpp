#include "config/output_file.h"

#include <fcntl.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <utility>

#include "config/input_file.h"

namespace armctl {

namespace {

// A name beside path that nothing holds yet: DIR/.NAME.<16 hex digits>.
std::string temporary_beside(const std::string& path) {
  const std::size_t slash = path.rfind('/');
  const std::string dir = slash == std::string::npos ? "" : path.substr(0, slash + 1);
  const std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
  std::uint64_t r = 0;
  if (::getrandom(&r, sizeof r, 0) != static_cast<ssize_t>(sizeof r)) {
    thread_local std::uint64_t counter = 0;
    r = (static_cast<std::uint64_t>(::getpid()) << 32) ^ ++counter;
  }
  char suffix[17];
  std::snprintf(suffix, sizeof suffix, "%016llx", static_cast<unsigned long long>(r));
  return dir + "." + name + "." + suffix;
}

// Moves temporary to path; kKeep: only if nothing is there (renameat2's RENAME_NOREPLACE, or a
// hard link where the file system has not that). 0 or an errno.
int move_into_place(const std::string& temporary, const std::string& path, Existing existing) {
  if (existing == Existing::kReplace) {
    return std::rename(temporary.c_str(), path.c_str()) == 0 ? 0 : errno;
  }
  if (::renameat2(AT_FDCWD, temporary.c_str(), AT_FDCWD, path.c_str(), RENAME_NOREPLACE) == 0) {
    return 0;
  }
  if (errno != EINVAL && errno != ENOSYS) return errno;
  if (::link(temporary.c_str(), path.c_str()) != 0) return errno;
  ::unlink(temporary.c_str());
  return 0;
}

}  // namespace

OutputFile::OutputFile(std::string path, Existing existing, mode_t mode)
    : path_(std::move(path)), existing_(existing) {
  if (path_.empty() || path_.back() == '/' || path_.find('\0') != std::string::npos) {
    refuse("not a file name");
    return;
  }
  struct stat st {};
  if (::lstat(path_.c_str(), &st) != 0) {
    if (errno == ENOENT) {
      open_temporary(mode);
    } else {
      fail(errno);
    }
  } else if (S_ISLNK(st.st_mode)) {
    refuse("is a symbolic link; not followed (name the file itself)");
  } else if (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode)) {
    open_in_place();
  } else if (!S_ISREG(st.st_mode)) {
    refuse(std::string("is ") + file_kind(st.st_mode) + ", not a regular file");
  } else if (existing_ == Existing::kKeep) {
    fail(EEXIST);
  } else {
    open_temporary(mode);
  }
}

void OutputFile::open_temporary(mode_t mode) {
  int fd = -1;
  for (int attempt = 0; attempt < 16 && fd < 0; ++attempt) {
    temporary_ = temporary_beside(path_);
    fd = ::open(temporary_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC | O_NOCTTY,
                mode);
    if (fd < 0 && errno != EEXIST) break;
  }
  const int err = errno;
  if (fd < 0) {
    temporary_.clear();
    fail(err);
    return;
  }
  stream_ = ::fdopen(fd, "w");
  if (stream_ == nullptr) {
    ::close(fd);
    fail(err);
  }
}

void OutputFile::open_in_place() {
  // O_NONBLOCK for the open only: a FIFO with no reader fails at once (ENXIO).
  const int fd = ::open(path_.c_str(), O_WRONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  struct stat st {};
  if (fd < 0 || ::fstat(fd, &st) != 0) {
    fail(errno);
    if (fd >= 0) ::close(fd);
    return;
  }
  if (!S_ISCHR(st.st_mode) && !S_ISFIFO(st.st_mode)) {  // swapped since the lstat
    ::close(fd);
    refuse("changed while it was opened");
    return;
  }
  (void)::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
  stream_ = ::fdopen(fd, "w");
  if (stream_ == nullptr) {
    fail(errno);
    ::close(fd);
  }
}

OutputFile::~OutputFile() {
  if (stream_ != nullptr) std::fclose(stream_);
  if (!temporary_.empty()) ::unlink(temporary_.c_str());
}

void OutputFile::fail(int err) {
  if (err == 0) err = EIO;
  refuse(err == EEXIST ? "exists; not replaced" : std::strerror(err));
  if (!temporary_.empty()) ::unlink(temporary_.c_str());
  temporary_.clear();
}

void OutputFile::refuse(const std::string& why) {
  why_ = why;
  error_ = printable(path_) + ": cannot write: " + why;
}

bool OutputFile::commit() {
  if (stream_ == nullptr) return false;
  errno = 0;
  const bool written = std::fflush(stream_) == 0 && std::ferror(stream_) == 0;
  int err = errno;
  const bool closed = std::fclose(stream_) == 0;
  if (err == 0) err = errno;
  stream_ = nullptr;
  if (written && closed && !temporary_.empty()) {
    err = move_into_place(temporary_, path_, existing_);
  }
  if (!written || !closed || err != 0) {
    fail(err);
    return false;
  }
  temporary_.clear();
  return true;
}

std::optional<std::string> write_file(const std::string& path, const std::string& text,
                                      Existing existing, mode_t mode) {
  OutputFile f(path, existing, mode);
  if (f.ok()) (void)std::fwrite(text.data(), 1, text.size(), f.stream());
  if (f.commit()) return std::nullopt;
  return f.error();
}

}  // namespace armctl
