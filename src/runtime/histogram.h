// Timing histogram with 1 us bins, as cyclictest keeps: written by one thread (the loop) with
// relaxed atomic stores, read by another (the supervisor) at any time without locks.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <limits>

namespace armctl {

struct TimingSummary {
  double min_us = 0.0, mean_us = 0.0, p50_us = 0.0, p99_us = 0.0, p999_us = 0.0, max_us = 0.0;
  std::uint64_t samples = 0;
  std::uint64_t overflow = 0;  // samples beyond the last bin
};

class TimingHistogram {
 public:
  static constexpr std::size_t kBins = 10000;  // 0..9999 us; beyond counts as overflow

  // Single writer.
  void record(std::int64_t ns) noexcept {
    if (ns < 0) ns = 0;
    const auto us = static_cast<std::uint64_t>(ns / 1000);
    auto& bin = us < kBins ? bins_[us] : overflow_;
    bin.store(bin.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    if (ns < min_ns_.load(std::memory_order_relaxed)) min_ns_.store(ns, std::memory_order_relaxed);
    if (ns > max_ns_.load(std::memory_order_relaxed)) max_ns_.store(ns, std::memory_order_relaxed);
    // Saturating: a sum past int64 (292 years of nanoseconds, or garbage fed by a telemetry
    // file) must pin the mean high, not wrap it negative.
    const std::int64_t sum = sum_ns_.load(std::memory_order_relaxed);
    const std::int64_t room = std::numeric_limits<std::int64_t>::max() - sum;
    sum_ns_.store(ns > room ? std::numeric_limits<std::int64_t>::max() : sum + ns,
                  std::memory_order_relaxed);
    count_.store(count_.load(std::memory_order_relaxed) + 1, std::memory_order_release);
  }

  // Any thread. Percentiles are the bin (whole microseconds) where the cumulative count first
  // reaches the fraction, which is how a cyclictest histogram is read.
  [[nodiscard]] TimingSummary summary() const noexcept {
    TimingSummary s;
    s.samples = count_.load(std::memory_order_acquire);
    if (s.samples == 0) return s;
    s.min_us = static_cast<double>(min_ns_.load(std::memory_order_relaxed)) / 1e3;
    s.max_us = static_cast<double>(max_ns_.load(std::memory_order_relaxed)) / 1e3;
    s.mean_us = static_cast<double>(sum_ns_.load(std::memory_order_relaxed)) / 1e3 /
                static_cast<double>(s.samples);
    s.overflow = overflow_.load(std::memory_order_relaxed);
    std::uint64_t total = s.overflow;
    for (const auto& b : bins_) total += b.load(std::memory_order_relaxed);
    const auto rank = [total](double f) {
      return static_cast<std::uint64_t>(f * static_cast<double>(total) + 0.999999);
    };
    const std::uint64_t r50 = rank(0.5), r99 = rank(0.99), r999 = rank(0.999);
    std::uint64_t cum = 0;
    bool d50 = false, d99 = false, d999 = false;
    for (std::size_t i = 0; i < kBins; ++i) {
      cum += bins_[i].load(std::memory_order_relaxed);
      const double v = static_cast<double>(i);
      if (!d50 && cum >= r50) s.p50_us = v, d50 = true;
      if (!d99 && cum >= r99) s.p99_us = v, d99 = true;
      if (!d999 && cum >= r999) {
        s.p999_us = v, d999 = true;
        break;
      }
    }
    if (!d50) s.p50_us = s.max_us;
    if (!d99) s.p99_us = s.max_us;
    if (!d999) s.p999_us = s.max_us;
    return s;
  }

  // The samples in coarse bins for a display: bin k holds [edges[k-1], edges[k]) us (from 0 for
  // k = 0); the last, the samples at or beyond the last edge, overflow included. Off the loop.
  static constexpr std::array<std::size_t, 12> kCoarseEdgesUs{2,   5,   10,   20,   50,   100,
                                                              200, 500, 1000, 2000, 5000, 10000};
  [[nodiscard]] std::array<std::uint64_t, kCoarseEdgesUs.size() + 1> coarse() const noexcept {
    std::array<std::uint64_t, kCoarseEdgesUs.size() + 1> out{};
    std::size_t k = 0;
    for (std::size_t i = 0; i < kBins; ++i) {
      while (k < kCoarseEdgesUs.size() && i >= kCoarseEdgesUs[k]) ++k;
      out[k] += bins_[i].load(std::memory_order_relaxed);
    }
    out.back() += overflow_.load(std::memory_order_relaxed);
    return out;
  }

  [[nodiscard]] std::uint64_t bin(std::size_t i) const noexcept {
    return bins_[i].load(std::memory_order_relaxed);
  }

 private:
  std::array<std::atomic<std::uint64_t>, kBins> bins_{};
  std::atomic<std::uint64_t> overflow_{0};
  std::atomic<std::int64_t> min_ns_{std::numeric_limits<std::int64_t>::max()};
  std::atomic<std::int64_t> max_ns_{0};
  std::atomic<std::int64_t> sum_ns_{0};
  std::atomic<std::uint64_t> count_{0};
};

}  // namespace armctl
