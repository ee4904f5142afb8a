// Drains the loop's telemetry ring on its own thread: CSV rows (every n-th tick) and the run's
// contouring statistics (every tick). The loop never waits for it.
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "base/unique_fd.h"
#include "runtime/metrics.h"
#include "runtime/spsc_ring.h"
#include "runtime/tick_record.h"

namespace armctl {

// Bounds the disk a long run takes (a day at 1 kHz is ~30 GB): once the file reaches max_bytes
// it becomes PATH.1 (PATH.1 becomes PATH.2, ... up to PATH.<keep>; the oldest is deleted) and a
// new PATH starts, with its own header. A regular file already there at start is kept the same
// way, so a restart never overwrites the last run. Pipes and devices are written as they are.
struct TelemetryFiles {
  std::uint64_t max_bytes = 0;  // 0: no limit, no rotation
  int keep = 1;                 // rotated files kept, >= 1
};

// The black box (libfranka attaches its last records to an error): the writer keeps the last
// `capacity` ticks (every tick, whatever the decimation) in a buffer sized here, and when a
// fault latches writes them, up to and including the fault tick, as a telemetry CSV
// DIR/blackbox-YYYYmmdd-HHMMSS-tickN.csv (never over an existing file).
struct BlackBoxOptions {
  std::size_t capacity = 0;  // ticks kept; 0: off
  std::string dir;
};

class TelemetryWriter {
 public:
  // path empty: statistics only. Throws TelemetryError if the file cannot be opened (or an
  // existing one cannot be moved aside).
  TelemetryWriter(SpscRing<TickRecord>& ring, const std::string& path, int decimation,
                  double settle_s, TelemetryFiles files = {});
  ~TelemetryWriter();
  TelemetryWriter(const TelemetryWriter&) = delete;
  TelemetryWriter& operator=(const TelemetryWriter&) = delete;

  // Before start(): allocates the black box's buffer.
  void set_black_box(const BlackBoxOptions& options);
  // Before start(): every record drained is also pushed into tap while *wanted is true (the
  // live stream's feed: the loop's ring has one consumer, this thread). A full tap drops the
  // record, counted in tap_dropped().
  void set_tap(SpscRing<TickRecord>* tap, const std::atomic<bool>* wanted) noexcept {
    tap_ = tap;
    tap_wanted_ = wanted;
  }
  [[nodiscard]] std::uint64_t tap_dropped() const noexcept {
    return tap_dropped_.load(std::memory_order_relaxed);
  }
  void start();
  // Drains what is left, flushes and closes the file, joins the thread.
  void stop();

  [[nodiscard]] std::uint64_t rows_written() const noexcept {
    return rows_.load(std::memory_order_acquire);
  }
  // Contouring statistics so far (consistent once stop() returned; approximate before).
  [[nodiscard]] double contour_pp_m() const noexcept { return pp_.load(std::memory_order_relaxed); }
  [[nodiscard]] double contour_rms_m() const noexcept {
    return rms_.load(std::memory_order_relaxed);
  }
  [[nodiscard]] double contour_true_pp_m() const noexcept {
    return true_pp_.load(std::memory_order_relaxed);
  }
  // Tracking error |y_d - y| over the same ticks as the contouring statistics [m].
  [[nodiscard]] double track_max_m() const noexcept {
    return track_max_.load(std::memory_order_relaxed);
  }
  [[nodiscard]] double track_rms_m() const noexcept {
    return track_rms_.load(std::memory_order_relaxed);
  }
  [[nodiscard]] double max_abs_u_V() const noexcept {
    return umax_.load(std::memory_order_relaxed);
  }
  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  // "" while every row reached the file; else what failed (the file is closed at that point:
  // no later row is written, the statistics above go on).
  [[nodiscard]] std::string error() const;
  // Rows a stream sink (a FIFO) did not take because its reader was behind: lost, not waited
  // for.
  [[nodiscard]] std::uint64_t sink_dropped() const noexcept {
    return sink_dropped_.load(std::memory_order_relaxed);
  }
  // Black boxes written so far, and the last one's path (or what failed).
  [[nodiscard]] std::uint64_t black_boxes() const noexcept {
    return black_boxes_.load(std::memory_order_acquire);
  }
  [[nodiscard]] std::string last_black_box() const;
  // How many times the file reached max_bytes and was moved aside.
  [[nodiscard]] std::uint64_t rotations() const noexcept {
    return rotations_.load(std::memory_order_acquire);
  }

 private:
  void drain();
  void write_black_box(std::uint64_t fault_tick);
  void body();
  // PATH -> PATH.1 -> ... -> PATH.<keep>; false with errno set if a rename failed.
  bool shift_files() const;
  // A new PATH with its header; false with error (and errno) set.
  bool open_file(std::string& error);
  // One row (or the header) to a stream sink, whole or not at all; false if it was dropped
  // (a row is counted in sink_dropped()) or writing stopped.
  bool write_stream(const char* data, std::size_t len, bool is_row);
  // Records the first failure, cuts the file back to its last whole row, closes it: no more
  // rows.
  void fail_file(int err);
  // The unflushed rows to the file; false (and the file closed) if that failed.
  bool flush(std::uint64_t rows);
  // A file that reached max_bytes is flushed and moved aside, a new one opened.
  bool rotate_if_full(std::uint64_t& unflushed_rows);

  static constexpr std::size_t kBufferBytes = 1 << 20;  // a whole drain's rows, even after a stall

  SpscRing<TickRecord>& ring_;
  std::string path_;
  int decimation_;
  std::unique_ptr<char[]> buffer_;  // the stdio buffer of file_ (outlives it: see stop())
  std::FILE* file_ = nullptr;
  UniqueFd stream_fd_;  // a FIFO or device sink, written with write(2), non-blocking
  bool stream_header_pending_ = false;
  TelemetryFiles files_;
  bool rotating_ = false;              // a regular file with a size limit
  bool regular_ = false;               // a regular file (may be cut back to its last whole row)
  std::uint64_t bytes_in_file_ = 0;    // written to the current file, buffered or not
  std::uint64_t committed_bytes_ = 0;  // of those, flushed whole (the end of a row)
  ContourStats stats_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> rows_{0};
  std::atomic<int> error_errno_{0};  // the errno of the first failed write, 0 none
  std::atomic<std::uint64_t> rotations_{0};
  std::atomic<std::uint64_t> sink_dropped_{0};
  std::atomic<double> pp_{0.0}, rms_{0.0}, umax_{0.0}, true_pp_{0.0};
  std::atomic<double> track_max_{0.0}, track_rms_{0.0};
  LoopState prev_state_ = LoopState::kReady;
  SpscRing<TickRecord>* tap_ = nullptr;
  const std::atomic<bool>* tap_wanted_ = nullptr;
  std::atomic<std::uint64_t> tap_dropped_{0};
  BlackBoxOptions box_options_;
  std::vector<TickRecord> box_;  // a ring: box_next_ % size() is the oldest once full
  std::uint64_t box_next_ = 0;
  std::atomic<std::uint64_t> black_boxes_{0};
  mutable std::mutex box_mutex_;  // guards box_path_ (writer and supervisor, off the loop)
  std::string box_path_;
};

}  // namespace armctl
