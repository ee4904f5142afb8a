// run.reload_on_change (daemon/config_watch.h) on a real directory: a write of the file, or a
// rename over it, makes one reload due once it has been quiet for 200 ms; other files do not.
#include <gtest/gtest.h>
#include <poll.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "daemon/config_watch.h"

namespace armctl {
namespace config_watch_test {

using namespace std::chrono_literals;

// Waits (bounded) until the watch's descriptor is readable.
bool watch_readable(const ConfigWatch& w) {
  pollfd p{w.fd(), POLLIN, 0};
  return poll(&p, 1, 5000) == 1 && (p.revents & POLLIN) != 0;
}

class ConfigWatchTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/armctl-watch-XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    path_ = dir_ + "/armctl.yaml";
    std::ofstream(path_) << "a: 1\n";
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string dir_, path_;
};

TEST_F(ConfigWatchTest, WriteOfTheFileMakesOneReloadDueAfterAQuietPeriod) {
  ConfigWatch w;
  ASSERT_TRUE(w.watch(path_));
  ASSERT_GE(w.fd(), 0);
  const auto t0 = ConfigWatch::Clock::now();
  EXPECT_FALSE(w.take_due(t0 + 1s)) << "nothing written yet";
  std::ofstream(path_) << "a: 2\n";
  ASSERT_TRUE(watch_readable(w));
  w.on_readable(t0);
  EXPECT_FALSE(w.take_due(t0 + 100ms)) << "not quiet for 200 ms yet";
  EXPECT_TRUE(w.take_due(t0 + 200ms));
  EXPECT_FALSE(w.take_due(t0 + 300ms)) << "one reload per change";
}

TEST_F(ConfigWatchTest, EditorsRenameOverTheFileCountsAndOtherFilesDoNot) {
  ConfigWatch w;
  ASSERT_TRUE(w.watch(path_));
  const auto t0 = ConfigWatch::Clock::now();
  std::ofstream(dir_ + "/other.yaml") << "b: 1\n";
  ASSERT_TRUE(watch_readable(w));
  w.on_readable(t0);
  EXPECT_FALSE(w.take_due(t0 + 1s)) << "another file in the directory";
  std::ofstream(dir_ + "/.armctl.yaml.swp") << "a: 3\n";
  ASSERT_EQ(std::rename((dir_ + "/.armctl.yaml.swp").c_str(), path_.c_str()), 0);
  ASSERT_TRUE(watch_readable(w));
  w.on_readable(t0 + 1s);
  EXPECT_TRUE(w.take_due(t0 + 1200ms));
}

TEST_F(ConfigWatchTest, MissingDirectoryIsRefusedAndStopEndsTheWatch) {
  ConfigWatch w;
  EXPECT_FALSE(w.watch(dir_ + "/no/such/armctl.yaml"));
  EXPECT_EQ(w.fd(), -1);
  ASSERT_TRUE(w.watch(path_));
  w.stop();
  EXPECT_EQ(w.fd(), -1);
}

}  // namespace config_watch_test
}  // namespace armctl
