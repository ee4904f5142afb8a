#include "runtime/telemetry_csv.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <string_view>

#include "runtime/telemetry_columns.h"

namespace armctl {

namespace {

// The header line, newline included, from the column table: with the timing columns or without
// (they are the table's last, so a header without them is a prefix). Built at compile time.
constexpr std::size_t header_length(bool with_timing) {
  std::size_t n = 0;
  for (const TelemetryColumn& c : kTelemetryColumns) {
    if (c.presence == ColumnPresence::kTiming && !with_timing) break;
    n += c.name.size() + 1;  // a comma after it, or the newline after the last
  }
  return n;
}

template <bool kWithTiming>
constexpr std::array<char, header_length(kWithTiming)> kCsvHeader = [] {
  std::array<char, header_length(kWithTiming)> line{};
  std::size_t at = 0;
  for (const TelemetryColumn& c : kTelemetryColumns) {
    if (c.presence == ColumnPresence::kTiming && !kWithTiming) break;
    if (at > 0) line[at++] = ',';
    for (const char ch : c.name) line[at++] = ch;
  }
  line[at] = '\n';
  return line;
}();

// How is_telemetry_or_empty recognises a file: the header's first three columns and their
// commas ("tick,t,state,").
constexpr std::string_view kCsvHeaderStart(kCsvHeader<false>.data(),
                                           kTelemetryColumns[0].name.size() +
                                               kTelemetryColumns[1].name.size() +
                                               kTelemetryColumns[2].name.size() + 3);

// Appends to the row in buf[0, cap), as one snprintf of the whole row into buf[0, cap) would
// have written it: at most cap - 1 characters (a cell that does not fit is cut, and what
// follows is dropped). Requires len < cap.
void append_csv_separator(char* buf, std::size_t& len, std::size_t cap) noexcept {
  if (len + 1 < cap) buf[len++] = ',';
}
void append_csv_cell(char* buf, std::size_t& len, std::size_t cap, const TelemetryColumn& c,
                     const TickRecord& r) noexcept {
  const std::size_t room = cap - len;
  const int n = format_telemetry_cell(buf + len, room, c, r);
  len += std::min<std::size_t>(n < 0 ? 0 : static_cast<std::size_t>(n), room - 1);
}

}  // namespace

void write_csv_header(std::FILE* f, bool with_timing) {
  if (with_timing) {
    std::fwrite(kCsvHeader<true>.data(), 1, kCsvHeader<true>.size(), f);
  } else {
    std::fwrite(kCsvHeader<false>.data(), 1, kCsvHeader<false>.size(), f);
  }
}

std::size_t csv_header_bytes(bool with_timing) { return header_length(with_timing); }

std::size_t format_csv_row(char* buf, const TickRecord& r, bool with_timing) noexcept {
  // The columns before the timing ones take at most kMainCap - 1 bytes, so that the timing
  // columns and the newline always have room (kCsvRowMaxBytes - 1 in all); a cell that does not
  // fit is cut, never written past its cap. No row comes near that (see kCsvRowMaxBytes).
  constexpr std::size_t kMainCap = kCsvRowMaxBytes - 64;
  constexpr std::size_t kTimingCap = kCsvRowMaxBytes - 1;
  std::size_t len = 0;
  for (std::size_t i = 0; i < kTelemetryColumnCount; ++i) {
    const TelemetryColumn& c = kTelemetryColumns[i];
    const bool timing = c.presence == ColumnPresence::kTiming;
    if (timing && !with_timing) break;  // the timing columns are the last
    const std::size_t cap = timing ? kTimingCap : kMainCap;
    if (i > 0) append_csv_separator(buf, len, cap);
    append_csv_cell(buf, len, cap, c, r);
  }
  buf[len++] = '\n';
  return len;
}

void write_csv_row(std::FILE* f, const TickRecord& r, bool with_timing) {
  char buf[kCsvRowMaxBytes];
  const std::size_t len = format_csv_row(buf, r, with_timing);
  std::fwrite(buf, 1, len, f);
}

bool is_telemetry_or_empty(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY | O_NOFOLLOW);
  if (fd < 0) return false;
  char head[16] = {};
  const ssize_t n = ::read(fd, head, sizeof head - 1);
  ::close(fd);
  if (n == 0) return true;
  static_assert(kCsvHeaderStart.size() < sizeof head);
  return n > 0 && std::strncmp(head, kCsvHeaderStart.data(), kCsvHeaderStart.size()) == 0;
}

TelemetrySink open_telemetry_sink(const std::string& path) {
  TelemetrySink sink;
  struct stat st {};
  const bool exists = ::lstat(path.c_str(), &st) == 0;
  if (exists && S_ISDIR(st.st_mode)) {
    sink.error = path + ": telemetry path is a directory";
    return sink;
  }
  if (exists && S_ISLNK(st.st_mode)) {
    // Followed, a link planted in a directory others can write (/tmp) would have the daemon,
    // maybe root, create or fill the file it names.
    sink.error = path + ": telemetry path is a symbolic link; not followed (name the file itself)";
    return sink;
  }
  if (exists && S_ISREG(st.st_mode) && st.st_size > 0 && !is_telemetry_or_empty(path)) {
    sink.error = path +
                 ": exists and is not armctl telemetry (its first line is not the telemetry "
                 "header); refusing to overwrite it";
    return sink;
  }
  const bool stream = exists && !S_ISREG(st.st_mode);
  // A previous run's telemetry is replaced by a new file, never truncated in place: a hard link
  // planted at the name keeps its other names' content. O_EXCL | O_NOFOLLOW: a link or a file
  // put there since the checks above is refused (EEXIST), not followed.
  if (exists && !stream && ::unlink(path.c_str()) != 0 && errno != ENOENT) {
    sink.error = path + ": cannot replace the previous telemetry: " + std::strerror(errno);
    return sink;
  }
  // O_NONBLOCK always: a FIFO without a reader fails at once (ENXIO) instead of waiting.
  const int flags =
      O_WRONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY | O_NOFOLLOW | (stream ? 0 : O_CREAT | O_EXCL);
  sink.fd.reset(::open(path.c_str(), flags, 0644));
  if (!sink.fd.valid()) {
    sink.error = errno == ENXIO ? path +
                                      ": telemetry path is a FIFO with no reader (start the "
                                      "reader first)"
                                : path + ": cannot write telemetry: " + std::strerror(errno);
    return sink;
  }
  struct stat opened {};
  sink.regular = ::fstat(sink.fd.get(), &opened) == 0 && S_ISREG(opened.st_mode);
  if (sink.regular) {
    // A regular file never blocks: blocking writes, so that stdio sees no EAGAIN.
    (void)::fcntl(sink.fd.get(), F_SETFL, ::fcntl(sink.fd.get(), F_GETFL) & ~O_NONBLOCK);
  }
  return sink;
}

}  // namespace armctl
