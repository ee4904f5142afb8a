// Where the daemon's black boxes go (daemon/daemon_files.h). (How its files are written:
// test_output_file.cpp.)
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "daemon/daemon_files.h"

namespace armctl {
namespace daemon_files_test {

TEST(DaemonFiles, BlackBoxDirIsConfiguredElseSystemdsStateDirectoryElseTmp) {
  EXPECT_EQ(black_box_dir("/srv/boxes", "/var/lib/armctl"), "/srv/boxes");
  EXPECT_EQ(black_box_dir("", "/var/lib/armctl"), "/var/lib/armctl");
  EXPECT_EQ(black_box_dir("", "/var/lib/armctl:/var/lib/other"), "/var/lib/armctl");
  EXPECT_EQ(black_box_dir("", ""), "/tmp");
  EXPECT_EQ(black_box_dir("", nullptr), "/tmp");
}

TEST(DaemonFiles, AConfigurationPathIsMadeAbsoluteAgainstTheWorkingDirectory) {
  EXPECT_EQ(absolute_path("base.yaml", "/srv/rig"), "/srv/rig/base.yaml");
  EXPECT_EQ(absolute_path("./etc/base.yaml", "/srv/rig/"), "/srv/rig/etc/base.yaml");
  EXPECT_EQ(absolute_path("/etc/armctl/rig.yaml", "/srv/rig"), "/etc/armctl/rig.yaml");
  EXPECT_EQ(absolute_path("", "/srv/rig"), "");
  EXPECT_EQ(absolute_path("base.yaml"), std::filesystem::current_path().string() + "/base.yaml");
}

}  // namespace daemon_files_test
}  // namespace armctl
