// armctl-comedi's info and read/write against a fake comedi_test: the description's lines and
// one instruction per read or write.
#ifdef ARMCTL_HAVE_COMEDI
#include <gtest/gtest.h>

#include "hal/comedi/comedi_probe.h"
#include "hal/comedi/fake_comedi_device.h"

namespace armctl::comedi {
namespace {

TEST(ComediProbe, DescribesEachSubdeviceWithItsChannelsMaxdataAndRanges) {
  const FakeComediDevice dev(comedi_test_device_info());
  EXPECT_EQ(describe_device(dev, "/dev/comedi0"),
            "/dev/comedi0: driver comedi_test, board comedi_test, 2 subdevices\n"
            "  0: " +
                describe(SubdeviceType::kAi) +
                ", 8 channels, maxdata 0xffff, ranges 0: [-10, 10] V 1: [-5, 5] V\n"
                "  1: " +
                describe(SubdeviceType::kAo) +
                ", 8 channels, maxdata 0xffff, ranges 0: [-10, 10] V 1: [-5, 5] V\n");
}

TEST(ComediProbe, SingleInsnWritesAndReadsOneChannel) {
  FakeComediDevice dev(comedi_test_device_info());
  Sample code = 0x1234;
  ASSERT_TRUE(single_insn(dev, true, 1, 3, 0, code));
  EXPECT_EQ(dev.value(1, 3), 0x1234u);
  Sample read = 0;
  ASSERT_TRUE(single_insn(dev, false, 1, 3, 1, read));
  EXPECT_EQ(read, 0x1234u);
  ASSERT_EQ(dev.log().size(), 2u);
  EXPECT_EQ(dev.log()[1].insn, kInsnRead);
  EXPECT_EQ(dev.log()[1].range, 1u);
  EXPECT_FALSE(single_insn(dev, false, 7, 0, 0, read));  // no such subdevice
}

}  // namespace
}  // namespace armctl::comedi
#endif
