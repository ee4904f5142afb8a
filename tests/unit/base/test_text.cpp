// Splitting and trimming text (base/text.h).
#include <gtest/gtest.h>

#include <string>
#include <string_view>
#include <vector>

#include "base/text.h"

namespace armctl {
namespace {

TEST(Text, SplitGivesOneMorePieceThanSeparators) {
  EXPECT_EQ(split("a,b,,c", ','), (std::vector<std::string>{"a", "b", "", "c"}));
  EXPECT_EQ(split("", ','), (std::vector<std::string>{""}));
  EXPECT_EQ(split("a,", ','), (std::vector<std::string>{"a", ""}));
  EXPECT_EQ(split(",", ','), (std::vector<std::string>{"", ""}));
  EXPECT_EQ(split("line 1\nline 2\n", '\n'), (std::vector<std::string>{"line 1", "line 2", ""}));
}

TEST(Text, SplitIntoViewsReusesTheVectorAndPointsIntoTheText) {
  const std::string text = "x|yy|z";
  std::vector<std::string_view> out = {"stale", "stale", "stale", "stale", "stale"};
  split(text, '|', out);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[1], "yy");
  EXPECT_EQ(out[1].data(), text.data() + 2);
}

TEST(Text, TrimTakesTheBlanksOffEitherEdge) {
  EXPECT_EQ(trim(" \t a b \r"), "a b");
  EXPECT_EQ(trim(" \t\r"), "");
  EXPECT_EQ(trim(""), "");
  EXPECT_EQ(trim_front("  a  "), "a  ");
  EXPECT_EQ(trim_back("  a  "), "  a");
  EXPECT_EQ(trim("\t a \t", " "), "\t a \t");
  EXPECT_EQ(trim_back(" 5 \r", " \r"), " 5");
}

}  // namespace
}  // namespace armctl
