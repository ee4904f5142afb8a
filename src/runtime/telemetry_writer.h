// Drains the loop's telemetry ring on its own thread: CSV rows (every n-th tick) and the run's
// contouring statistics (every tick). The loop never waits for it.
#pragma once

#include <atomic>
#include <cstdio>
#include <string>
#include <thread>

#include "runtime/metrics.h"
#include "runtime/spsc_ring.h"
#include "runtime/tick_record.h"

namespace armctl {

class TelemetryWriter {
 public:
  // path empty: statistics only. Throws std::runtime_error if the file cannot be opened.
  TelemetryWriter(SpscRing<TickRecord>& ring, const std::string& path, int decimation,
                  double settle_s);
  ~TelemetryWriter();
  TelemetryWriter(const TelemetryWriter&) = delete;
  TelemetryWriter& operator=(const TelemetryWriter&) = delete;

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
  [[nodiscard]] double max_abs_u_V() const noexcept {
    return umax_.load(std::memory_order_relaxed);
  }
  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  // "" while every row reached the file; else what failed (the file is closed at that point:
  // no later row is written, the statistics above go on).
  [[nodiscard]] std::string error() const;

 private:
  void drain();
  void body();

  SpscRing<TickRecord>& ring_;
  std::string path_;
  int decimation_;
  std::FILE* file_ = nullptr;
  ContourStats stats_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> rows_{0};
  std::atomic<int> error_errno_{0};  // the errno of the first failed write, 0 none
  std::atomic<double> pp_{0.0}, rms_{0.0}, umax_{0.0}, true_pp_{0.0};
  LoopState prev_state_ = LoopState::kReady;
};

}  // namespace armctl
