// The tuning room's readers of numbers (--grid's values, a gains fragment's gains) take
// base/numbers.h's one rule for signs: "+-5" is not -5.
#include <gtest/gtest.h>

#include <string>

#include "tuning/errors.h"
#include "tuning/gain_space.h"
#include "tuning/gains_yaml.h"
#include "tuning/text.h"

namespace armctl {
namespace {

template <typename F>
std::string tune_error(F f) {
  try {
    f();
  } catch (const TuneError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(TuneNumbers, AGridValueWithTwoSignsIsNotANumber) {
  const auto grid = [](const std::string& spec) {
    return tune_error(
        [&] { (void)parse_gain_space(spec, ControllerKind::kSyntheticVelocity, false, 1e-3); });
  };
  EXPECT_EQ(grid("Ko=+-5|2"), "--grid: 'Ko=+-5|2': '+-5' is not a number");
  EXPECT_EQ(grid("Ko=x|2"), "--grid: 'Ko=x|2': 'x' is not a number");
  EXPECT_EQ(grid("Ko=+4| 8 "), "accepted");
}

TEST(TuneNumbers, AFragmentGainWithTwoSignsIsNotANumber) {
  const auto fragment = [](const std::string& kp) {
    return tune_error([&] {
      (void)parse_fragment("controller:\n  synthetic_velocity:\n    Kp: [" + kp + ", 1]\n", "f");
    });
  };
  const std::string refusal = "f: controller.synthetic_velocity.Kp: expected a list of 2 numbers";
  EXPECT_EQ(fragment("+-5"), refusal);
  EXPECT_EQ(fragment("--5"), refusal);
  EXPECT_EQ(fragment("abc"), refusal);
  EXPECT_EQ(fragment("+5"), "accepted");
}

TEST(TuneNumbers, PairTextIsTheShortestRoundTrip) {
  EXPECT_EQ(tuning_text::pair_text(Vec2(0.1, 250)), "[0.1, 250]");
  double v = 0.0;
  EXPECT_TRUE(tuning_text::parse_double(" \t0.25 \r", v));
  EXPECT_EQ(v, 0.25);
  EXPECT_FALSE(tuning_text::parse_double("+-0.25", v));
}

}  // namespace
}  // namespace armctl
