#include "runtime/telemetry_writer.h"

#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>

#include "runtime/telemetry_csv.h"

namespace armctl {

TelemetryWriter::TelemetryWriter(SpscRing<TickRecord>& ring, const std::string& path,
                                 int decimation, double settle_s)
    : ring_(ring), path_(path), decimation_(decimation < 1 ? 1 : decimation), stats_(settle_s) {
  if (!path_.empty()) {
    file_ = std::fopen(path_.c_str(), "w");
    if (!file_) {
      throw std::runtime_error(path_ + ": cannot write telemetry: " + std::strerror(errno));
    }
    std::setvbuf(file_, nullptr, _IOFBF, 1 << 20);
    write_csv_header(file_, true);
  }
}

TelemetryWriter::~TelemetryWriter() { stop(); }

void TelemetryWriter::start() {
  thread_ = std::thread([this] { body(); });
}

void TelemetryWriter::drain() {
  std::uint64_t unflushed_rows = 0;
  TickRecord r;
  while (ring_.pop(r)) {
    stats_.add(r);
    // Every n-th tick, and always the ticks where something happened (a state change, a
    // configuration swap), so that decimation never hides an event.
    const bool event = r.config_applied || r.state != prev_state_;
    prev_state_ = r.state;
    if (file_ && (event || r.tick % static_cast<std::uint64_t>(decimation_) == 0)) {
      write_csv_row(file_, r, true);
      ++unflushed_rows;
    }
  }
  // Flushed every drain (20 ms): a crash loses at most that much, and a failed write (disk
  // full, I/O error) shows within 20 ms. rows_written() counts only rows that reached the file.
  if (file_ && unflushed_rows > 0) {
    errno = 0;
    if (std::fflush(file_) != 0 || std::ferror(file_) != 0) {
      error_errno_.store(errno != 0 ? errno : EIO, std::memory_order_release);
      std::fclose(file_);  // what cannot be written is dropped; the statistics go on
      file_ = nullptr;
    } else {
      rows_.fetch_add(unflushed_rows, std::memory_order_release);
    }
  }
  pp_.store(stats_.peak_to_peak_m(), std::memory_order_relaxed);
  rms_.store(stats_.rms_m(), std::memory_order_relaxed);
  umax_.store(stats_.max_abs_u_V(), std::memory_order_relaxed);
  true_pp_.store(stats_.true_peak_to_peak_m(), std::memory_order_relaxed);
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
}

std::string TelemetryWriter::error() const {
  const int e = error_errno_.load(std::memory_order_acquire);
  if (e == 0) return "";
  return path_ + ": telemetry write failed (" + std::strerror(e) +
         "); writing stopped, rows after " + std::to_string(rows_written()) + " are lost";
}

}  // namespace armctl
