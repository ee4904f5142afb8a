// field_count (config/field_count.h): what the reload classification's static_asserts rely on.
#include <gtest/gtest.h>

#include <array>
#include <string>

#include "config/config.h"
#include "config/field_count.h"

namespace armctl {
namespace field_count_test {

struct Two {
  double a = 1.0;
  int b = 2;
};
struct Mixed {  // the member kinds the config sections hold
  Vec2 v{1.0, 2.0};
  std::array<double, 2> arr{};
  std::string s;
  bool flag = false;
  Two nested;
  static constexpr int kNotAField = 3;
};
struct MixedPlusOne {
  Vec2 v{1.0, 2.0};
  std::array<double, 2> arr{};
  std::string s;
  bool flag = false;
  Two nested;
  double added = 0.0;
};

TEST(FieldCount, CountsEveryMemberOnceAndNoStatic) {
  static_assert(field_count<Two>() == 2);
  static_assert(field_count<Mixed>() == 5);
  static_assert(field_count<MixedPlusOne>() == 6);  // one more field, one more count
  // The shipped sections, member by member (the numbers the daemon's asserts hold).
  EXPECT_EQ(field_count<LimitsConfig>(), 13u);
  EXPECT_EQ(field_count<ComediConfig>(), 11u);
  EXPECT_EQ(field_count<Config>(), 17u);  // 12 sections and five of the files (config.h)
}

}  // namespace field_count_test
}  // namespace armctl
