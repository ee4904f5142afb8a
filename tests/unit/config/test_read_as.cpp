// Reading a file for someone who may read less than this process (config/read_as.h,
// daemon/peer_access.h): decided by the mode bits of the file actually opened and of every
// directory on the way to it, symlinks resolved one by one. Needs root to give files to other
// owners.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <filesystem>
#include <fstream>
#include <string>

#include "config/input_file.h"
#include "config/read_as.h"
#include "daemon/peer_access.h"

namespace armctl {
namespace read_as_test {

class ReadAsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (geteuid() != 0) GTEST_SKIP() << "needs root to give files to other owners";
    char tmpl[] = "/tmp/armctl-read-as-XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    ASSERT_EQ(chmod(dir_.c_str(), 0755), 0);
  }
  void TearDown() override {
    if (!dir_.empty()) std::filesystem::remove_all(dir_);
  }
  // A root-owned file with text, mode mode.
  std::string file(const std::string& name, mode_t mode, const std::string& text = "x: 1\n") {
    std::string path = dir_ + "/" + name;
    std::ofstream(path) << text;
    EXPECT_EQ(chmod(path.c_str(), mode), 0);
    return path;
  }
  // What InputFile says when it opens path as reader: "" if it opened it, else its error.
  static std::string open_error(const ReaderIdentity& reader, const std::string& path) {
    const ReadOnBehalfOf scope(reader);
    const InputFile f(path, "config file");
    return f.ok() ? "" : f.error();
  }
  static ReaderIdentity nobody(gid_t gid = 65534) {
    return ReaderIdentity{65534, gid, {}, "the client (uid 65534)", ""};
  }
  std::string dir_;
};

TEST_F(ReadAsTest, TheReaderMayReadOnlyWhatTheModeBitsAllow) {
  const std::string f = file("c.yaml", 0600);
  EXPECT_EQ(open_error(nobody(), f),
            f + ": the client (uid 65534) may not read this file; nothing was read");
  EXPECT_NE(open_error(nobody(0), f), "");
  ASSERT_EQ(chmod(f.c_str(), 0640), 0);
  EXPECT_NE(open_error(nobody(), f), "");
  EXPECT_EQ(open_error(nobody(0), f), "") << "group-readable, and its primary group";
  ReaderIdentity supplementary = nobody();
  supplementary.groups = {0};
  EXPECT_EQ(open_error(supplementary, f), "") << "group-readable, and in the group";
  ASSERT_EQ(chown(f.c_str(), 65534, 0), 0);
  ASSERT_EQ(chmod(f.c_str(), 0060), 0);
  EXPECT_NE(open_error(supplementary, f), "") << "the owner's bits count for the owner";
  ASSERT_EQ(chmod(f.c_str(), 0644), 0);
  EXPECT_EQ(open_error(nobody(), f), "");
  ASSERT_EQ(chmod(dir_.c_str(), 0700), 0);
  EXPECT_NE(open_error(nobody(), f), "") << "a directory it cannot search hides the file";
  ASSERT_EQ(chmod(dir_.c_str(), 0755), 0);
  EXPECT_NE(open_error(nobody(), "relative.yaml"), "") << "a client sends absolute paths";
  EXPECT_EQ(open_error(nobody(), dir_ + "/none.yaml"),
            dir_ + "/none.yaml: cannot open config file: No such file or directory");
}

TEST_F(ReadAsTest, ASymlinkIsJudgedByWhatItReachesAndTheWayThere) {
  const std::string secret = file("secret.yaml", 0600);
  const std::string open = file("open.yaml", 0644);
  // The client's own directory, its links in it.
  const std::string mine = dir_ + "/client";
  ASSERT_EQ(mkdir(mine.c_str(), 0755), 0);
  ASSERT_EQ(chown(mine.c_str(), 65534, 65534), 0);
  ASSERT_EQ(symlink(secret.c_str(), (mine + "/to-secret").c_str()), 0);
  ASSERT_EQ(symlink("../open.yaml", (mine + "/to-open").c_str()), 0);
  ASSERT_EQ(symlink("to-open", (mine + "/chain").c_str()), 0);
  ASSERT_EQ(symlink("loop", (mine + "/loop").c_str()), 0);
  EXPECT_NE(open_error(nobody(), mine + "/to-secret"), "");
  EXPECT_EQ(open_error(nobody(), mine + "/to-open"), "");
  EXPECT_EQ(open_error(nobody(), mine + "/chain"), "") << "a link to a link, relative";
  EXPECT_EQ(open_error(nobody(), mine + "/loop"),
            mine + "/loop: cannot open config file: Too many levels of symbolic links");
  // A directory link on the way: the directory it reaches must be searchable.
  const std::string closed = dir_ + "/closed";
  ASSERT_EQ(mkdir(closed.c_str(), 0700), 0);
  file("closed/open.yaml", 0644);
  ASSERT_EQ(symlink(closed.c_str(), (mine + "/d").c_str()), 0);
  EXPECT_NE(open_error(nobody(), mine + "/d/open.yaml"), "");
  ASSERT_EQ(chmod(closed.c_str(), 0711), 0);
  EXPECT_EQ(open_error(nobody(), mine + "/d/open.yaml"), "");
  EXPECT_EQ(open_error(nobody(), mine + "/d/../open.yaml"), "")
      << ".. after a directory link is the parent of what it reached";
}

TEST_F(ReadAsTest, AHardLinkIsJudgedByTheFileItNames) {
  const std::string secret = file("secret.yaml", 0600);
  const std::string link = dir_ + "/link.yaml";
  ASSERT_EQ(::link(secret.c_str(), link.c_str()), 0);
  EXPECT_NE(open_error(nobody(), link), "");
}

TEST_F(ReadAsTest, SpecialFilesAreRefusedWithoutOpening) {
  const std::string fifo = dir_ + "/f.yaml";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0666), 0);
  EXPECT_EQ(open_error(nobody(), fifo), fifo + ": config file is a FIFO, not a regular file");
  EXPECT_EQ(open_error(nobody(), "/dev/zero"),
            "/dev/zero: config file is a character device, not a regular file");
  EXPECT_EQ(open_error(nobody(), dir_), dir_ + ": config file is a directory, not a regular file");
  EXPECT_EQ(open_error(nobody(), "/"), "/: config file is a directory, not a regular file");
}

TEST_F(ReadAsTest, TheScopeCoversOnlyItsThreadAndItsLifetime) {
  const std::string secret = file("secret.yaml", 0600);
  {
    const ReadOnBehalfOf scope(nobody());
    EXPECT_FALSE(InputFile(secret, "file").ok());
    {
      const ReadOnBehalfOf inner(nobody(0));
      ASSERT_EQ(chmod(secret.c_str(), 0640), 0);
      EXPECT_TRUE(InputFile(secret, "file").ok()) << "the innermost scope counts";
      ASSERT_EQ(chmod(secret.c_str(), 0600), 0);
    }
    EXPECT_FALSE(InputFile(secret, "file").ok());
    ReaderIdentity own = nobody();
    own.own_file = secret;
    const ReadOnBehalfOf exempt(own);
    EXPECT_TRUE(InputFile(secret, "file").ok()) << "the daemon's own config file";
  }
  EXPECT_TRUE(InputFile(secret, "file").ok()) << "no scope: read as this process";
}

TEST(PeerReader, RootAndTheDaemonsOwnUserReadAsTheDaemon) {
  EXPECT_FALSE(peer_reader(PeerCredentials{getpid(), 0, 0}, ""));
  EXPECT_FALSE(peer_reader(PeerCredentials{getpid(), geteuid(), getegid()}, ""));
  // Another uid: its pid is ours, whose /proc status names another uid, so only its primary
  // group counts.
  const auto r = peer_reader(PeerCredentials{getpid(), geteuid() + 1, 7}, "/etc/armctl.yaml");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->uid, geteuid() + 1);
  EXPECT_EQ(r->gid, 7u);
  EXPECT_TRUE(r->groups.empty());
  EXPECT_EQ(r->who, "the client (uid " + std::to_string(geteuid() + 1) + ")");
  EXPECT_EQ(r->own_file, "/etc/armctl.yaml");
}

}  // namespace read_as_test
}  // namespace armctl
