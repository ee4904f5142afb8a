#include "runtime/telemetry_writer.h"

#include <pthread.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <stdexcept>

#include "config/output_file.h"
#include "runtime/errors.h"
#include "runtime/telemetry_csv.h"

namespace armctl {

TelemetryWriter::TelemetryWriter(SpscRing<TickRecord>& ring, const std::string& path,
                                 int decimation, double settle_s, TelemetryFiles files)
    : ring_(ring),
      path_(path),
      decimation_(decimation < 1 ? 1 : decimation),
      files_(files),
      stats_(settle_s) {
  if (files_.keep < 1) files_.keep = 1;
  if (path_.empty()) return;
  struct stat st {};
  const bool exists = ::lstat(path_.c_str(), &st) == 0;  // a symlink is refused at the open
  // Only a regular file is rotated: a FIFO or a device (/dev/null) is written as it is. What
  // is moved aside must be telemetry: a config file named by mistake is refused, not renamed.
  regular_ = !exists || S_ISREG(st.st_mode);
  rotating_ = files_.max_bytes > 0 && regular_;
  if (rotating_ && exists && st.st_size > 0) {
    if (!is_telemetry_or_empty(path_)) {
      throw TelemetryError(path_ +
                           ": exists and is not armctl telemetry (its first line is not the "
                           "telemetry header); refusing to move it aside or overwrite it");
    }
    if (!shift_files()) {
      throw TelemetryError(path_ + ": cannot keep the previous telemetry as " + path_ +
                           ".1: " + std::strerror(errno));
    }
  }
  std::string error;
  if (!open_file(error)) throw TelemetryError(error);
}

bool TelemetryWriter::open_file(std::string& error) {
  TelemetrySink sink = open_telemetry_sink(path_);
  if (!sink.fd.valid()) {
    error = sink.error;
    return false;
  }
  regular_ = sink.regular;
  rotating_ = rotating_ && regular_;
  if (!regular_) {
    // A stream (FIFO, device): each row is one write(2) of less than PIPE_BUF, whole or not at
    // all; a full pipe drops the row (counted) rather than block the writer.
    // The header goes with the first drain, so that a failing device (/dev/full) shows as a
    // failed write, as a full disk does, not as a failed start.
    stream_fd_ = std::move(sink.fd);
    stream_header_pending_ = true;
    return true;
  }
  file_ = fdopen(sink.fd.get(), "w");
  if (!file_) {
    error = path_ + ": cannot write telemetry: " + std::strerror(errno);
    return false;
  }
  (void)sink.fd.release();  // file_ closes it now
  // Our own buffer: glibc ignores setvbuf's size without one (it takes st_blksize, 4 KiB).
  if (!buffer_) buffer_ = std::make_unique<char[]>(kBufferBytes);
  std::setvbuf(file_, buffer_.get(), _IOFBF, kBufferBytes);
  write_csv_header(file_, true);
  bytes_in_file_ = csv_header_bytes(true);
  committed_bytes_ = bytes_in_file_;  // the header is whole once any byte after it is written
  return true;
}

bool TelemetryWriter::write_stream(const char* data, std::size_t len, bool is_row) {
  const ssize_t n = ::write(stream_fd_.get(), data, len);
  if (n == static_cast<ssize_t>(len)) return true;
  if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
    if (is_row) sink_dropped_.fetch_add(1, std::memory_order_relaxed);  // the reader is behind
    return false;
  }
  // The reader went away (EPIPE), or an error: writing stops, as for a file.
  error_errno_.store(n < 0 ? errno : EIO, std::memory_order_release);
  stream_fd_.reset();
  return false;
}

bool TelemetryWriter::shift_files() const {
  const auto name = [this](int i) { return i == 0 ? path_ : path_ + "." + std::to_string(i); };
  // The oldest (PATH.<keep>) is replaced by rename; ENOENT: that one does not exist yet.
  for (int i = files_.keep - 1; i >= 0; --i) {
    if (std::rename(name(i).c_str(), name(i + 1).c_str()) != 0 && errno != ENOENT) return false;
  }
  return true;
}

void TelemetryWriter::fail_file(int err) {
  error_errno_.store(err != 0 ? err : EIO, std::memory_order_release);
  if (file_) {
    // What stdio wrote of the failed buffer may end inside a row: a regular file is cut back
    // to the end of the last row that was flushed whole, so a reader never meets half a row.
    // A file shorter than that never got its whole header: nothing of it is kept.
    struct stat st {};
    if (regular_ && ::fstat(fileno(file_), &st) == 0) {
      const auto size = static_cast<std::uint64_t>(st.st_size);
      (void)::ftruncate(fileno(file_),
                        static_cast<off_t>(size >= committed_bytes_ ? committed_bytes_ : 0));
    }
    std::fclose(file_);  // what cannot be written is dropped; the statistics go on
  }
  file_ = nullptr;
}

// Every drain (20 ms) and before a rotation: a crash loses at most that much, and a failed
// write (disk full, I/O error) shows within 20 ms. rows_written() counts only rows that
// reached the file.
bool TelemetryWriter::flush(std::uint64_t rows) {
  errno = 0;
  if (std::fflush(file_) != 0 || std::ferror(file_) != 0) {
    fail_file(errno);
    return false;
  }
  committed_bytes_ = bytes_in_file_;
  rows_.fetch_add(rows, std::memory_order_release);
  return true;
}

// Called after every row: the row that takes the file to max_bytes is the last one in it, so
// a rotated file holds at least max_bytes and less than max_bytes + one row, whatever the
// machine's speed or the drain's timing.
bool TelemetryWriter::rotate_if_full(std::uint64_t& unflushed_rows) {
  if (!rotating_ || bytes_in_file_ < files_.max_bytes) return true;
  if (!flush(unflushed_rows)) return false;
  unflushed_rows = 0;
  std::fclose(file_);
  file_ = nullptr;
  errno = 0;
  std::string error;
  if (!shift_files() || !open_file(error)) {
    fail_file(errno);
    return false;
  }
  rotations_.fetch_add(1, std::memory_order_release);
  return true;
}

TelemetryWriter::~TelemetryWriter() { stop(); }

void TelemetryWriter::start() {
  thread_ = std::thread([this] {
    pthread_setname_np(pthread_self(), "armctl-telem");
    body();
  });
}

void TelemetryWriter::drain() {
  std::uint64_t unflushed_rows = 0;
  if (stream_fd_.valid() && stream_header_pending_) {
    char header[kCsvRowMaxBytes];
    std::FILE* mem = fmemopen(header, sizeof header, "w");
    if (mem != nullptr) {
      write_csv_header(mem, true);
      const long len = std::ftell(mem);
      std::fclose(mem);
      if (len > 0) (void)write_stream(header, static_cast<std::size_t>(len), false);
    }
    stream_header_pending_ = false;
  }
  TickRecord r;
  const bool tap = tap_ != nullptr && tap_wanted_->load(std::memory_order_acquire);
  while (ring_.pop(r)) {
    stats_.add(r);
    if (tap && !tap_->push(r)) tap_dropped_.fetch_add(1, std::memory_order_relaxed);
    // Every n-th tick, and always the ticks where something happened (a state change, a
    // configuration swap), so that decimation never hides an event.
    const bool event = r.config_applied || r.state != prev_state_;
    const bool fault_latched = r.state == LoopState::kFault && prev_state_ != LoopState::kFault;
    prev_state_ = r.state;
    if (!box_.empty()) {
      box_[box_next_ % box_.size()] = r;
      ++box_next_;
      if (fault_latched) write_black_box(r.tick);
    }
    const bool wanted = event || r.tick % static_cast<std::uint64_t>(decimation_) == 0;
    if (stream_fd_.valid() && wanted) {
      char row[kCsvRowMaxBytes];
      const std::size_t len = format_csv_row(row, r, true);
      if (write_stream(row, len, true)) rows_.fetch_add(1, std::memory_order_release);
    } else if (file_ && wanted) {
      char row[kCsvRowMaxBytes];
      const std::size_t len = format_csv_row(row, r, true);
      errno = 0;
      // A full buffer is written out inside the row's fwrite: its errno is the one to keep.
      if (std::fwrite(row, 1, len, file_) != len || std::ferror(file_) != 0) {
        fail_file(errno);
      } else {
        bytes_in_file_ += len;
        ++unflushed_rows;
        (void)rotate_if_full(unflushed_rows);
      }
    }
  }
  if (file_ && unflushed_rows > 0) (void)flush(unflushed_rows);
  pp_.store(stats_.peak_to_peak_m(), std::memory_order_relaxed);
  rms_.store(stats_.rms_m(), std::memory_order_relaxed);
  umax_.store(stats_.max_abs_u_V(), std::memory_order_relaxed);
  true_pp_.store(stats_.true_peak_to_peak_m(), std::memory_order_relaxed);
  track_max_.store(stats_.track_max_m(), std::memory_order_relaxed);
  track_rms_.store(stats_.track_rms_m(), std::memory_order_relaxed);
}

void TelemetryWriter::set_black_box(const BlackBoxOptions& options) {
  box_options_ = options;
  box_.assign(options.capacity, TickRecord{});
  box_next_ = 0;
}

void TelemetryWriter::write_black_box(std::uint64_t fault_tick) {
  char stamp[32] = "unknown-time";
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  if (localtime_r(&now, &tm) != nullptr) std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", &tm);
  const std::string path =
      box_options_.dir + "/blackbox-" + stamp + "-tick" + std::to_string(fault_tick) + ".csv";
  std::string outcome = path;
  // Never over an existing file nor through a link planted at that name; a failed write (a
  // full disk) leaves no file (config/output_file.h).
  OutputFile f(path, Existing::kKeep);
  if (f.ok()) {
    write_csv_header(f.stream(), true);
    const std::uint64_t n = std::min<std::uint64_t>(box_next_, box_.size());
    char row[kCsvRowMaxBytes];
    for (std::uint64_t i = box_next_ - n; i < box_next_; ++i) {
      const std::size_t len = format_csv_row(row, box_[i % box_.size()], true);
      std::fwrite(row, 1, len, f.stream());
    }
  }
  if (!f.commit()) outcome = "cannot write " + path + ": " + f.why();
  {
    const std::lock_guard<std::mutex> lock(box_mutex_);
    box_path_ = outcome;
  }
  black_boxes_.fetch_add(1, std::memory_order_release);
}

std::string TelemetryWriter::last_black_box() const {
  const std::lock_guard<std::mutex> lock(box_mutex_);
  return box_path_;
}

void TelemetryWriter::body() {
  while (!stop_.load(std::memory_order_acquire)) {
    drain();
    // 20 ms at 1 kHz is 20 records; the ring holds tens of seconds, so this never falls behind.
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  drain();
}

void TelemetryWriter::stop() {
  if (thread_.joinable()) {
    stop_.store(true, std::memory_order_release);
    thread_.join();
  } else {
    drain();
  }
  if (file_) {
    std::fclose(file_);  // drain() flushed and checked every row
    file_ = nullptr;
  }
  stream_fd_.reset();
  // Drained for the last time: the tap (and its flag, another object's) is never touched
  // again, not even by the destructor's stop().
  tap_ = nullptr;
  tap_wanted_ = nullptr;
}

std::string TelemetryWriter::error() const {
  const int e = error_errno_.load(std::memory_order_acquire);
  if (e == 0) return "";
  return path_ + ": telemetry write failed (" + std::strerror(e) +
         "); writing stopped, rows after " + std::to_string(rows_written()) + " are lost";
}

}  // namespace armctl
