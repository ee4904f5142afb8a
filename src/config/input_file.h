// Reading a file that a person named: a config at start-up, a reload, a tune fragment, a
// telemetry CSV. The name may be careless or hostile (a FIFO that blocks open(2) forever,
// /dev/zero that never ends, a directory), so a file is read only if it is a regular file
// (symlinks followed), opened without blocking, and never past a hard byte limit counted
// while reading (st_size is checked too, but not trusted alone). Within a ReadOnBehalfOf scope
// (config/read_as.h: the daemon reading for a control-socket client) a file is opened only as
// that reader could open it, decided on the file actually opened.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "base/unique_fd.h"

namespace armctl {

struct ReaderIdentity;

// "a FIFO", "a directory", "a character device", ...: what a mode that is not a regular file
// is, for messages.
[[nodiscard]] const char* file_kind(unsigned mode);

// An open regular file (read-only, close-on-exec), or why not: "PATH: is a FIFO, not a regular
// file", "PATH: cannot open: No such file or directory". what names the file's role in the
// messages ("config file", "telemetry").
class InputFile {
 public:
  InputFile(const std::string& path, const char* what);
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  [[nodiscard]] bool ok() const noexcept { return fd_.valid(); }
  [[nodiscard]] int fd() const noexcept { return fd_.get(); }
  [[nodiscard]] const std::string& error() const noexcept { return error_; }
  [[nodiscard]] std::uint64_t size() const noexcept { return size_; }  // at open
  // Releases the descriptor to the caller (who then closes it).
  int release() noexcept { return fd_.release(); }

 private:
  void open_on_behalf(const std::string& path, const char* what, const ReaderIdentity& reader);
  void open_as_this_process(const std::string& path, const char* what);

  UniqueFd fd_;
  std::uint64_t size_ = 0;
  std::string error_;
};

// The whole text of a regular file of at most max_bytes, or nullopt with error set (the
// InputFile errors, or "PATH: config file is larger than N bytes (is this a config file?)").
[[nodiscard]] std::optional<std::string> read_input_file(const std::string& path,
                                                         std::size_t max_bytes, const char* what,
                                                         std::string& error);

// s with every control character and DEL written as \n, \t, \xNN (and \ as \\; bytes from
// 0x80 are kept, so UTF-8 names stay readable): a string that came from outside (a path, a
// request) can then be logged without forging lines or terminal escapes.
[[nodiscard]] std::string printable(const std::string& s);

}  // namespace armctl
