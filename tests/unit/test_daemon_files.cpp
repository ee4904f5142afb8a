// The daemon's own files (daemon/daemon_files.h): whole-file writes that report their failure,
// never over a black box's existing file, and where black boxes go.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "daemon/daemon_files.h"
#include "support/test_support.h"

namespace armctl {
namespace daemon_files_test {

TEST(DaemonFiles, WritesTheWholeTextAndRefusesToReplaceWhenCreatingNew) {
  char tmpl[] = "/tmp/armctl-files-XXXXXX";
  ASSERT_NE(mkdtemp(tmpl), nullptr);
  const std::string dir = tmpl;
  const std::string path = dir + "/summary.json";
  EXPECT_EQ(write_whole_file(path, "{\"ok\":true}\n", true), "");
  EXPECT_EQ(test::file_text(path), "{\"ok\":true}\n");
  EXPECT_EQ(write_whole_file(path, "other\n", true), "File exists");
  EXPECT_EQ(test::file_text(path), "{\"ok\":true}\n") << "an existing file is left alone";
  EXPECT_EQ(write_whole_file(path, "replaced\n", false), "");
  EXPECT_EQ(test::file_text(path), "replaced\n");
  EXPECT_EQ(write_whole_file(dir + "/no/such/dir/x", "x", false), "No such file or directory");
  std::filesystem::remove_all(dir);
}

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
