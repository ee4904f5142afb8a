// The Comedi backend writes 0 V and drops the enable on every way out: destructor and close().
#ifdef ARMCTL_HAVE_COMEDI
#include <gtest/gtest.h>

#include "support/comedi_fixtures.h"

namespace armctl::comedi {
namespace {

using test::comedi_test_config;
using test::make;
using test::rig_config_with_enable;

TEST(ComediShutdown, DestructorWritesZeroVoltsAndDropsTheEnable) {
  FakeComediDevice f(s626_device_info());
  ComediConfig c = rig_config_with_enable(ComediChannel{4, 7, 0, 1.0});
  {
    auto hal = make(c, f);
    ASSERT_EQ(hal->set_enable(true), HalStatus::kOk);
    ASSERT_EQ(hal->write(Eigen::Vector2d(7.5, -6.0)), HalStatus::kOk);
    EXPECT_NE(f.value(1, 0), 0x1fffu);
    EXPECT_EQ(f.value(4, 7), 1u);
  }
  EXPECT_EQ(f.value(1, 0), 0x1fffu);
  EXPECT_EQ(f.value(1, 1), 0x1fffu);
  EXPECT_EQ(f.value(4, 7), 0u);
}

TEST(ComediShutdown, CloseWritesZeroVoltsAndCanBeRepeated) {
  FakeComediDevice f(comedi_test_device_info());
  auto hal = make(comedi_test_config(), f);
  ASSERT_EQ(hal->write(Eigen::Vector2d(-4.0, 4.0)), HalStatus::kOk);
  hal->close();
  EXPECT_EQ(f.value(1, 0), 32768u);
  EXPECT_EQ(f.value(1, 1), 32768u);
  hal->close();
  EXPECT_EQ(f.value(1, 0), 32768u);
}

}  // namespace
}  // namespace armctl::comedi
#endif  // ARMCTL_HAVE_COMEDI
