// The timing histogram: percentiles from its bins, the overflow and the saturating sum.
#include <gtest/gtest.h>

#include "runtime/histogram.h"

namespace armctl {
namespace {

TEST(TimingHistogram, PercentilesFromOneMicrosecondBins) {
  TimingHistogram h;
  for (int i = 0; i < 989; ++i) h.record(3'400);  // 3 us bin
  for (int i = 0; i < 10; ++i) h.record(50'000);  // 50 us bin
  h.record(20'000'000);                           // 20 ms: beyond the bins
  const TimingSummary s = h.summary();
  EXPECT_EQ(s.samples, 1000u);
  EXPECT_DOUBLE_EQ(s.p50_us, 3.0);
  EXPECT_DOUBLE_EQ(s.p99_us, 50.0);   // rank 990 is the first 50 us sample
  EXPECT_DOUBLE_EQ(s.p999_us, 50.0);  // rank 999 is the last one
  EXPECT_DOUBLE_EQ(s.min_us, 3.4);
  EXPECT_DOUBLE_EQ(s.max_us, 20000.0);
  EXPECT_EQ(s.overflow, 1u);
}

// The coarse bins a scope draws: each sample in the bin its edges bound, the overflow in the
// last, nothing lost.
TEST(TimingHistogram, CoarseBinsHoldEverySampleBetweenTheirEdges) {
  TimingHistogram h;
  h.record(1'999);       // 1 us: below 2
  h.record(2'000);       // 2 us: [2, 5)
  h.record(4'999);       // 4 us: [2, 5)
  h.record(99'000);      // 99 us: [50, 100)
  h.record(100'000);     // 100 us: [100, 200)
  h.record(9'999'000);   // 9999 us: [5000, 10000)
  h.record(50'000'000);  // 50 ms: beyond the fine bins, in the last
  const auto c = h.coarse();
  ASSERT_EQ(c.size(), TimingHistogram::kCoarseEdgesUs.size() + 1);
  EXPECT_EQ(c[0], 1u);
  EXPECT_EQ(c[1], 2u);
  EXPECT_EQ(c[5], 1u);
  EXPECT_EQ(c[6], 1u);
  EXPECT_EQ(c[11], 1u);
  EXPECT_EQ(c[12], 1u);
  std::uint64_t total = 0;
  for (const std::uint64_t n : c) total += n;
  EXPECT_EQ(total, 7u);
}

TEST(TimingHistogram, PercentileInTheOverflowReportsTheMaximum) {
  TimingHistogram h;
  for (int i = 0; i < 10; ++i) h.record(12'000'000);
  const TimingSummary s = h.summary();
  EXPECT_DOUBLE_EQ(s.p50_us, 12000.0);
  EXPECT_DOUBLE_EQ(s.p999_us, 12000.0);
}

TEST(TimingHistogram, TheSumSaturatesInsteadOfWrapping) {
  TimingHistogram h;
  const std::int64_t big = std::numeric_limits<std::int64_t>::max() / 2 + 1;
  h.record(big);
  h.record(big);  // the sum would pass int64's maximum
  const TimingSummary s = h.summary();
  EXPECT_GT(s.mean_us, 0.0);
  EXPECT_DOUBLE_EQ(s.mean_us,
                   static_cast<double>(std::numeric_limits<std::int64_t>::max()) / 1e3 / 2.0);
}

}  // namespace
}  // namespace armctl
