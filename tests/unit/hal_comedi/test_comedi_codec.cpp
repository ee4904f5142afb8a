// The Comedi backend's arithmetic: counter unwrapping across the wrap in both directions, the
// s626's exact 0 V code, the generic comedi_from_phys mapping, sign, limits and offsets.
#ifdef ARMCTL_HAVE_COMEDI
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "hal/comedi/comedi_codec.h"

namespace armctl::comedi {
namespace {

constexpr RangeInfo kBip10{-10.0, 10.0, RangeUnit::kVolt};
constexpr RangeInfo kBip5{-5.0, 5.0, RangeUnit::kVolt};

// ---- Unwrapping ------------------------------------------------------------------------------

TEST(CountUnwrapper, TwentyFourBitWrapGoingUpIsOneStepNotAJump) {
  CountUnwrapper u(kS626CounterMaxdata);
  u.reset(0xfffffe);
  EXPECT_EQ(u.update(0xffffff), 1);
  EXPECT_EQ(u.update(0x000000), 2);  // the wrap
  EXPECT_EQ(u.update(0x000003), 5);
}

TEST(CountUnwrapper, TwentyFourBitWrapGoingDownIsOneStepNotAJump) {
  CountUnwrapper u(kS626CounterMaxdata);
  u.reset(0x000001);
  EXPECT_EQ(u.update(0x000000), -1);
  EXPECT_EQ(u.update(0xffffff), -2);  // the wrap
  EXPECT_EQ(u.update(0xfffffb), -6);
}

TEST(CountUnwrapper, PreloadZeroThenFirstMoveBackwardsIsNegative) {
  // The s626 counters are preloaded at 0: the first backward count reads 0xffffff.
  CountUnwrapper u(kS626CounterMaxdata);
  u.reset(kS626Preload, 0);
  EXPECT_EQ(u.update(0xffffff), -1);
  EXPECT_EQ(u.update(0x000000), 0);
}

TEST(CountUnwrapper, ManyRevolutionsBothWaysThroughTheWrapKeepTheTotal) {
  // A random walk of up to +-3000 counts per read over ~10^7 counts: the 64-bit total must
  // equal the true count exactly, however often the 24-bit latch wraps.
  for (const Sample maxdata : {kS626CounterMaxdata, Sample{0xffff}}) {
    const auto m = static_cast<std::int64_t>(maxdata) + 1;
    CountUnwrapper u(maxdata);
    std::int64_t truth = 5;  // counts since the preload
    const std::int64_t start_raw = m - 5;
    u.reset(static_cast<Sample>(start_raw), truth);
    std::mt19937_64 rng(7);
    std::uniform_int_distribution<std::int64_t> step(-3000, 3000);
    int wraps = 0;
    std::int64_t raw_prev = start_raw;
    for (int i = 0; i < 20000; ++i) {
      truth += step(rng) + (i < 10000 ? 1500 : -1500);  // drift up, then back down
      const std::int64_t raw = ((start_raw - 5 + truth) % m + m) % m;
      if (std::abs(raw - raw_prev) > m / 2) ++wraps;
      raw_prev = raw;
      ASSERT_EQ(u.update(static_cast<Sample>(raw)), truth) << "read " << i;
    }
    EXPECT_GT(wraps, maxdata == 0xffff ? 100 : 1) << "the walk must cross the wrap";
  }
}

TEST(CountUnwrapper, SixteenBitCodesUnwrapThroughTheSameCode) {
  CountUnwrapper u(0xffff);
  EXPECT_EQ(u.modulus(), 65536u);
  u.reset(65530);
  EXPECT_EQ(u.update(4), 10);
  EXPECT_EQ(u.update(65534), 4);       // back through the wrap
  EXPECT_EQ(u.update(33000), -32530);  // 32534 back is nearer than 33002 forward
}

// ---- Joint angles ----------------------------------------------------------------------------

TEST(EncoderScale, SignAndOffset) {
  const EncoderScale plus{M_PI / 4, 1.0, 2000};
  const EncoderScale minus{M_PI / 2, -1.0, 2000};
  EXPECT_DOUBLE_EQ(plus.angle(0), M_PI / 4);
  EXPECT_DOUBLE_EQ(plus.angle(2000), M_PI / 4 + 2 * M_PI);
  EXPECT_DOUBLE_EQ(plus.angle(-500), M_PI / 4 - M_PI / 2);
  EXPECT_DOUBLE_EQ(minus.angle(500), 0.0);
  EXPECT_DOUBLE_EQ(minus.angle(-2000), M_PI / 2 + 2 * M_PI);
  // One count of the stock s626 driver (x1, 2000 counts/rev) is 0.18 deg.
  EXPECT_NEAR((plus.angle(1) - plus.angle(0)) * 180 / M_PI, 0.18, 1e-12);
}

// ---- D/A coding ------------------------------------------------------------------------------

TEST(DacCodec, S626ZeroVoltsIsExactly0x1fff) {
  const DacCodec c(Board::kS626, kBip10, kS626AoMaxdata, 1.0, 10.0);
  EXPECT_EQ(c.zero_code(), 0x1fffu);
  EXPECT_EQ(c.encode(0.0), 0x1fffu);
  EXPECT_EQ(c.encode(-0.0), 0x1fffu);
  EXPECT_DOUBLE_EQ(c.decode(0x1fff), 0.0);
  // comedi_from_phys(0 V) is one step high, which is why the profile does not use it.
  EXPECT_EQ(linear_from_phys(0.0, kBip10, kS626AoMaxdata), 0x2000u);
}

TEST(DacCodec, S626FullScaleAndOneStep) {
  const DacCodec c(Board::kS626, kBip10, kS626AoMaxdata, 1.0, 10.0);
  EXPECT_EQ(c.encode(10.0), 0x3ffeu);  // 0x1fff + 0x1fff: the driver's largest magnitude
  EXPECT_EQ(c.encode(-10.0), 0x0000u);
  EXPECT_EQ(c.encode(25.0), 0x3ffeu);
  EXPECT_EQ(c.encode(-25.0), 0x0000u);
  const double step = 10.0 / 0x1fff;  // 1.2209 mV
  EXPECT_EQ(c.encode(step), 0x2000u);
  EXPECT_EQ(c.encode(-step), 0x1ffeu);
  EXPECT_EQ(c.encode(0.49 * step), 0x1fffu);
  EXPECT_NEAR(c.decode(c.encode(3.3)), 3.3, step / 2);
  EXPECT_NEAR(c.decode(c.encode(-7.77)), -7.77, step / 2);
}

TEST(DacCodec, GenericFollowsComediFromPhysAndComputesItsZeroCode) {
  const DacCodec c(Board::kGeneric, kBip10, 0xffff, 1.0, 10.0);
  EXPECT_EQ(c.zero_code(), 32768u);  // floor(32767.5 + 0.5), as comedi_from_phys
  EXPECT_EQ(c.encode(0.0), 32768u);
  EXPECT_EQ(c.encode(10.0), 0xffffu);
  EXPECT_EQ(c.encode(-10.0), 0u);
  EXPECT_EQ(c.encode(5.0), 49151u);  // floor(49151.25 + 0.5)
  const DacCodec c5(Board::kGeneric, kBip5, 0xfff, 1.0, 5.0);
  EXPECT_EQ(c5.zero_code(), linear_from_phys(0.0, kBip5, 0xfff));
  EXPECT_EQ(c5.zero_code(), 2048u);
  EXPECT_NEAR(linear_to_phys(c.encode(1.234), kBip10, 0xffff), 1.234, 20.0 / 0xffff);
}

TEST(DacCodec, SignFlipsTheOutput) {
  const DacCodec plus(Board::kS626, kBip10, kS626AoMaxdata, 1.0, 10.0);
  const DacCodec minus(Board::kS626, kBip10, kS626AoMaxdata, -1.0, 10.0);
  EXPECT_EQ(minus.encode(2.0), plus.encode(-2.0));
  EXPECT_EQ(minus.encode(-9.5), plus.encode(9.5));
  EXPECT_EQ(minus.encode(0.0), 0x1fffu);
}

TEST(DacCodec, VoltageLimitClampsAfterSign) {
  const DacCodec c(Board::kGeneric, kBip10, 0xffff, -1.0, 3.0);
  const DacCodec ref(Board::kGeneric, kBip10, 0xffff, 1.0, 10.0);
  EXPECT_EQ(c.encode(5.0), ref.encode(-3.0));
  EXPECT_EQ(c.encode(-5.0), ref.encode(3.0));
  EXPECT_EQ(c.encode(2.0), ref.encode(-2.0));
}

TEST(DacCodec, NonFiniteCommandGivesTheZeroCode) {
  const DacCodec c(Board::kS626, kBip10, kS626AoMaxdata, 1.0, 10.0);
  EXPECT_EQ(c.encode(NAN), 0x1fffu);
  EXPECT_EQ(c.encode(INFINITY), 0x1fffu);
  EXPECT_EQ(linear_from_phys(NAN, kBip10, 0xffff), 0u);
}

// ---- Messages --------------------------------------------------------------------------------

TEST(ComediMessages, OpenErrorNamesTheLikelyCauses) {
  EXPECT_EQ(open_error_message("/dev/comedi0", "No such file or directory", Board::kS626),
            "cannot open /dev/comedi0: No such file or directory (is the s626 module loaded? is "
            "this user in group iocard?)");
  EXPECT_EQ(open_error_message("/dev/comedi3", "Permission denied", Board::kGeneric),
            "cannot open /dev/comedi3: Permission denied (is the board's Comedi driver loaded? "
            "is this user in group iocard?)");
}

}  // namespace
}  // namespace armctl::comedi
#endif  // ARMCTL_HAVE_COMEDI
