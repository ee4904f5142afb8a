// The configuration's numbers take base/numbers.h's one rule for signs: "+-5" is refused with
// the message any other text where a number belongs gets.
#include <gtest/gtest.h>

#include <string>

#include "config/config.h"
#include "support/test_support.h"

namespace armctl {
namespace {

// The first error of sim.yaml with its loop.period_s written as `value`.
std::string period_error(const std::string& value) {
  std::string text = test::file_text(ARMCTL_SOURCE_DIR "/config/sim.yaml");
  text.replace(text.find("0.001 "), 5, value);
  const ConfigResult r = parse_config(text, "sim.yaml");
  return r.errors.empty() ? "accepted" : r.errors.front();
}

TEST(ConfigNumbers, TwoSignsAreRefusedAsAnyOtherNonNumberIs) {
  std::string expected = period_error("abc");
  ASSERT_NE(expected, "accepted");
  expected.replace(expected.find("abc"), 3, "+-5");
  EXPECT_EQ(period_error("+-5"), expected);
  EXPECT_NE(period_error("--5"), "accepted");
  EXPECT_EQ(period_error("+0.002"), "accepted");
  EXPECT_EQ(period_error("2e-3"), "accepted");
  EXPECT_NE(period_error(".inf"), "accepted");
}

}  // namespace
}  // namespace armctl
