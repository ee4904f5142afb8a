// Numbers as text (base/numbers.h): the shortest round-trip form and the one strict parse with
// its one rule for signs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "base/numbers.h"

namespace armctl {
namespace {

TEST(Numbers, ShortestTextReadsBackAsTheSameDouble) {
  EXPECT_EQ(shortest_text(0.1), "0.1");
  EXPECT_EQ(shortest_text(5.0), "5");
  EXPECT_EQ(shortest_text(-2.5e-7), "-2.5e-07");
  EXPECT_EQ(shortest_text(1.0 / 3.0), "0.3333333333333333");
  for (const double v : {0.1 + 0.2, std::numeric_limits<double>::min(),
                         std::numeric_limits<double>::max(), -1e-310, 123456.789}) {
    double back = 0.0;
    ASSERT_TRUE(parse_number(shortest_text(v), back)) << shortest_text(v);
    EXPECT_EQ(back, v);
  }
}

TEST(Numbers, OneOptionalLeadingSignThenTheNumber) {
  double v = 0.0;
  EXPECT_EQ(read_number("+5", v), NumberText::kOk);
  EXPECT_EQ(v, 5.0);
  EXPECT_EQ(read_number("-5", v), NumberText::kOk);
  EXPECT_EQ(v, -5.0);
  EXPECT_EQ(read_number("+.5e1", v), NumberText::kOk);
  EXPECT_EQ(v, 5.0);
  for (const char* bad : {"+-5", "-+5", "--5", "++5", "+", "-", "", " 5", "5 ", "5x", "0x10", "1,5",
                          "1_000", "5e", "+ 5"}) {
    v = 42.0;
    EXPECT_EQ(read_number(bad, v), NumberText::kNotNumber) << "'" << bad << "'";
    EXPECT_EQ(v, 42.0) << "a refused text leaves the value as it was: '" << bad << "'";
  }
}

TEST(Numbers, InfAndNanAreReadButNotFinite) {
  double v = 0.0;
  EXPECT_EQ(read_number("inf", v), NumberText::kNotFinite);
  EXPECT_TRUE(std::isinf(v));
  EXPECT_EQ(read_number("-inf", v), NumberText::kNotFinite);
  EXPECT_LT(v, 0.0);
  EXPECT_EQ(read_number("+nan", v), NumberText::kNotFinite);
  EXPECT_TRUE(std::isnan(v));
  EXPECT_EQ(read_number("+-inf", v), NumberText::kNotNumber);
  v = 1.0;
  EXPECT_FALSE(parse_number("inf", v));
  EXPECT_FALSE(parse_number("nan", v));
  EXPECT_EQ(v, 1.0) << "parse_number takes only a finite number";
}

TEST(Numbers, OutOfRangeIsItsOwnAnswer) {
  double d = 0.0;
  EXPECT_EQ(read_number("1e999", d), NumberText::kOutOfRange);
  EXPECT_EQ(read_number("1e-999", d), NumberText::kOutOfRange);
  EXPECT_EQ(read_number("1e999x", d), NumberText::kNotNumber);
  float f = 0.0f;
  EXPECT_EQ(read_number("1e39", f), NumberText::kOutOfRange);
  EXPECT_EQ(read_number("1e38", f), NumberText::kOk);
  std::uint32_t u = 0;
  EXPECT_EQ(read_number("4294967296", u), NumberText::kOutOfRange);
  EXPECT_EQ(read_number("4294967295", u), NumberText::kOk);
  EXPECT_EQ(u, 4294967295u);
}

TEST(Numbers, IntegersTakeTheSameSignRuleAndNoFraction) {
  long long i = 0;
  EXPECT_TRUE(parse_number("+12", i));
  EXPECT_EQ(i, 12);
  EXPECT_TRUE(parse_number("-12", i));
  EXPECT_EQ(i, -12);
  EXPECT_TRUE(parse_number("02000", i));
  EXPECT_EQ(i, 2000) << "decimal, never octal";
  for (const char* bad : {"+-12", "--12", "1.5", "1e3", "0x10", ""}) {
    EXPECT_FALSE(parse_number(bad, i)) << "'" << bad << "'";
  }
  unsigned u = 0;
  EXPECT_EQ(read_number("-1", u), NumberText::kNotNumber);
  EXPECT_EQ(read_number("-0", u), NumberText::kNotNumber);
}

}  // namespace
}  // namespace armctl
