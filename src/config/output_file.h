// Writing a file: the daemon's summary and black boxes, the tools' reports, fragments and
// merges. The daemon may run as root and its paths may be in a directory others can write
// (/tmp), where a planted symlink or hard link would make it create or clobber a file of the
// attacker's choosing. So:
// - a regular file is written to a new temporary file beside it (".NAME.<16 hex digits>",
//   created O_CREAT | O_EXCL | O_NOFOLLOW: never an existing file, never through a link) and
//   renamed into place once it is whole (a hard link at the name is replaced, its other names
//   untouched). A write that fails (a full disk: ENOSPC) removes the temporary and leaves
//   nothing, not a partial or 0-byte file; a file that was there is kept as it was;
// - a symlink at the name is refused, never followed nor replaced (its target is untouched;
//   it may be /dev/stdout, which must not become a regular file);
// - a character device or a FIFO (/dev/null, /dev/full, a pipe) is written in place, opened
//   without following a link, without creating and without blocking on a FIFO with no reader;
//   a directory, a block device or a socket is refused.
// Every error names the file. A crash while writing may leave the temporary (a dot-file).
#pragma once

#include <sys/types.h>

#include <cstdio>
#include <optional>
#include <string>

namespace armctl {

// Whether commit may replace a file that is already at the path (kKeep: EEXIST if anything,
// a dangling symlink too, is there).
enum class Existing { kReplace, kKeep };

class OutputFile {
 public:
  // mode: the file's mode, less the umask (as open(2) gives it).
  explicit OutputFile(std::string path, Existing existing = Existing::kReplace, mode_t mode = 0644);
  ~OutputFile();  // not committed: the temporary is removed
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  [[nodiscard]] bool ok() const noexcept { return stream_ != nullptr; }
  // Where the text goes (buffered); null if the temporary could not be created (see error).
  [[nodiscard]] std::FILE* stream() const noexcept { return stream_; }
  // Flushes, checks every step (the close too: some file systems report a full disk only
  // there) and renames into place. False: nothing is at the path that was not there before,
  // and error says why.
  [[nodiscard]] bool commit();
  // "PATH: cannot write: WHY", WHY as why() says; "" while nothing failed.
  [[nodiscard]] const std::string& error() const noexcept { return error_; }
  // "No space left on device", "exists; not replaced", "is a symbolic link; not followed ..."
  [[nodiscard]] const std::string& why() const noexcept { return why_; }

 private:
  void open_temporary(mode_t mode);
  void open_in_place();
  void fail(int err);
  void refuse(const std::string& why);

  std::string path_;
  std::string temporary_;
  Existing existing_;
  std::FILE* stream_ = nullptr;
  std::string error_;
  std::string why_;
};

// text to path through an OutputFile: nullopt, or its error.
[[nodiscard]] std::optional<std::string> write_file(const std::string& path,
                                                    const std::string& text,
                                                    Existing existing = Existing::kReplace,
                                                    mode_t mode = 0644);

}  // namespace armctl
