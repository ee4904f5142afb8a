// Whether a control-socket client could read a file itself (daemon/peer_access.h): the
// mode bits of the file and of every directory on the way, for the client's uid and groups.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "daemon/peer_access.h"

namespace armctl {
namespace peer_access_test {

TEST(PeerAccess, TheClientMayReadOnlyWhatItsModeBitsAllow) {
  if (geteuid() != 0) GTEST_SKIP() << "needs root to give files to other owners";
  char tmpl[] = "/tmp/armctl-peer-XXXXXX";
  ASSERT_NE(mkdtemp(tmpl), nullptr);
  const std::string dir = tmpl;
  ASSERT_EQ(chmod(dir.c_str(), 0755), 0);
  const std::string file = dir + "/c.yaml";
  std::ofstream(file) << "loop: {}\n";
  ASSERT_EQ(chown(file.c_str(), 0, 0), 0);
  // Another user (not root, not this process's uid); its pid is ours, whose /proc status names
  // another uid, so only its primary group counts.
  const PeerCredentials stranger{getpid(), 65534, 65534};
  const PeerCredentials in_group{getpid(), 65534, 0};

  ASSERT_EQ(chmod(file.c_str(), 0600), 0);
  EXPECT_EQ(peer_read_refusal(stranger, file),
            file + ": the client (uid 65534) may not read this file; nothing was read");
  EXPECT_NE(peer_read_refusal(in_group, file), "");
  EXPECT_EQ(peer_read_refusal(PeerCredentials{getpid(), 0, 0}, file), "") << "root reads all";

  ASSERT_EQ(chmod(file.c_str(), 0640), 0);
  EXPECT_NE(peer_read_refusal(stranger, file), "");
  EXPECT_EQ(peer_read_refusal(in_group, file), "") << "group-readable, and in the group";

  ASSERT_EQ(chmod(file.c_str(), 0644), 0);
  EXPECT_EQ(peer_read_refusal(stranger, file), "");
  ASSERT_EQ(chmod(dir.c_str(), 0700), 0);  // a directory it cannot search hides the file
  EXPECT_NE(peer_read_refusal(stranger, file), "");
  ASSERT_EQ(chmod(dir.c_str(), 0755), 0);

  // Through a symlink: what it points to is what is read, and what must be readable.
  const std::string link = dir + "/link.yaml";
  ASSERT_EQ(symlink(file.c_str(), link.c_str()), 0);
  ASSERT_EQ(chmod(file.c_str(), 0600), 0);
  EXPECT_NE(peer_read_refusal(stranger, link), "");
  EXPECT_NE(peer_read_refusal(stranger, "relative.yaml"), "") << "armctl sends absolute paths";
  std::filesystem::remove_all(dir);
}

}  // namespace peer_access_test
}  // namespace armctl
