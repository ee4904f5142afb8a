#include "config/input_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "config/read_as.h"

namespace armctl {

const char* file_kind(unsigned mode) {
  switch (mode & S_IFMT) {
    case S_IFREG:
      return "a regular file";
    case S_IFDIR:
      return "a directory";
    case S_IFIFO:
      return "a FIFO";
    case S_IFCHR:
      return "a character device";
    case S_IFBLK:
      return "a block device";
    case S_IFSOCK:
      return "a socket";
    case S_IFLNK:
      return "a symbolic link";
    default:
      return "not a regular file";
  }
}

InputFile::InputFile(const std::string& path, const char* what) {
  const std::string name = printable(path);
  if (path.find('\0') != std::string::npos) {
    error_ = name + ": " + what + ": the path holds a NUL byte";
    return;
  }
  if (const ReaderIdentity* reader = reading_on_behalf_of(); reader && path != reader->own_file) {
    open_on_behalf(path, what, *reader);
  } else {
    open_as_this_process(path, what);
  }
}

void InputFile::open_on_behalf(const std::string& path, const char* what,
                               const ReaderIdentity& reader) {
  const std::string name = printable(path);
  const OpenedAs o = open_as(path, reader);
  if (o.fd >= 0) {
    fd_.reset(o.fd);
    size_ = static_cast<std::uint64_t>(o.st.st_size);
  } else if (o.error == EACCES) {
    error_ = name + ": " + reader.who + " may not read this file; nothing was read";
  } else if (o.error != 0) {
    error_ = name + ": cannot open " + what + ": " + std::strerror(o.error);
  } else {
    error_ = name + ": " + what + " is " + file_kind(o.st.st_mode) + ", not a regular file";
  }
}

void InputFile::open_as_this_process(const std::string& path, const char* what) {
  const std::string name = printable(path);
  // stat first, so that a device is refused without even opening it; then open without
  // blocking (a FIFO swapped in meanwhile opens at once instead of waiting for a writer) and
  // check that what was opened is that same regular file.
  struct stat before {};
  if (::stat(path.c_str(), &before) != 0) {
    error_ = name + ": cannot open " + what + ": " + std::strerror(errno);
    return;
  }
  if (!S_ISREG(before.st_mode)) {
    error_ = name + ": " + what + " is " + file_kind(before.st_mode) + ", not a regular file";
    return;
  }
  UniqueFd fd(::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY));
  if (!fd.valid()) {
    error_ = name + ": cannot open " + what + ": " + std::strerror(errno);
    return;
  }
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0 || !S_ISREG(st.st_mode) || st.st_dev != before.st_dev ||
      st.st_ino != before.st_ino) {
    error_ = name + ": " + what + " changed while it was opened (now " + file_kind(st.st_mode) +
             "); refused";
    return;
  }
  fd_ = std::move(fd);
  size_ = static_cast<std::uint64_t>(st.st_size);
}

std::optional<std::string> read_input_file(const std::string& path, std::size_t max_bytes,
                                           const char* what, std::string& error) {
  InputFile f(path, what);
  if (!f.ok()) {
    error = f.error();
    return std::nullopt;
  }
  if (f.size() > max_bytes) {
    error = printable(path) + ": " + what + " is " + std::to_string(f.size()) +
            " bytes, more than the limit of " + std::to_string(max_bytes) +
            " (is this the right file?)";
    return std::nullopt;
  }
  std::string text;
  text.reserve(static_cast<std::size_t>(f.size()));
  char buf[8192];
  for (;;) {
    const ssize_t n = ::read(f.fd(), buf, sizeof buf);
    if (n == 0) break;
    if (n < 0) {
      if (errno == EINTR) continue;
      error = printable(path) + ": cannot read " + what + ": " + std::strerror(errno);
      return std::nullopt;
    }
    // Counted as it is read: a file that grows while read is refused at the limit.
    if (text.size() + static_cast<std::size_t>(n) > max_bytes) {
      error = printable(path) + ": " + what + " grew past the limit of " +
              std::to_string(max_bytes) + " bytes while it was read";
      return std::nullopt;
    }
    text.append(buf, static_cast<std::size_t>(n));
  }
  return text;
}

std::string printable(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c == '\\') {
      out += "\\\\";
    } else if (c < 0x20 || c == 0x7f) {
      static const char* const kHex = "0123456789abcdef";
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 0xf];
    } else {
      out += ch;
    }
  }
  return out;
}

}  // namespace armctl
