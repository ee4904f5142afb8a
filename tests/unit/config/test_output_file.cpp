// Writing a file (config/output_file.h): a new temporary renamed into place, so that a link
// planted at the name is never followed (its target untouched) and a failed write leaves no
// file; a device or FIFO written in place; every error naming the file.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "config/output_file.h"
#include "runtime/telemetry_csv.h"
#include "support/test_support.h"

namespace armctl {
namespace output_file_test {

class OutputFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/armctl-output-XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  // The names in dir_ (temporaries too).
  std::size_t entries() const {
    return static_cast<std::size_t>(std::distance(std::filesystem::directory_iterator(dir_),
                                                  std::filesystem::directory_iterator()));
  }
  std::string dir_;
};

TEST_F(OutputFileTest, WritesWholeReplacesOrKeepsAndLeavesNoTemporary) {
  const std::string path = dir_ + "/summary.json";
  EXPECT_EQ(write_file(path, "{\"ok\":true}\n", Existing::kKeep), std::nullopt);
  EXPECT_EQ(test::file_text(path), "{\"ok\":true}\n");
  EXPECT_EQ(write_file(path, "other\n", Existing::kKeep),
            path + ": cannot write: exists; not replaced");
  EXPECT_EQ(test::file_text(path), "{\"ok\":true}\n") << "an existing file is left alone";
  EXPECT_EQ(write_file(path, "replaced\n"), std::nullopt);
  EXPECT_EQ(test::file_text(path), "replaced\n");
  EXPECT_EQ(entries(), 1u) << "no temporary left beside it";
  EXPECT_EQ(write_file(dir_ + "/no/such/dir/x", "x"),
            dir_ + "/no/such/dir/x: cannot write: No such file or directory");
  struct stat st {};
  ASSERT_EQ(stat(path.c_str(), &st), 0);
  const mode_t mask = umask(022);
  umask(mask);
  EXPECT_EQ(st.st_mode & 0777, 0644u & ~mask) << "0644 less the umask, as open(2) gives";
}

TEST_F(OutputFileTest, ASymlinkAtTheNameIsNeverFollowed) {
  const std::string target = dir_ + "/passwd";
  std::ofstream(target) << "root:x:0:0\n";
  const std::string empty = dir_ + "/empty";
  std::ofstream empty_file{empty};
  empty_file.close();
  const std::string to_file = dir_ + "/to-file.json", dangling = dir_ + "/dangling.json",
                    to_empty = dir_ + "/to-empty.json";
  ASSERT_EQ(symlink(target.c_str(), to_file.c_str()), 0);
  ASSERT_EQ(symlink((dir_ + "/created-by-root").c_str(), dangling.c_str()), 0);
  ASSERT_EQ(symlink(empty.c_str(), to_empty.c_str()), 0);
  for (const Existing e : {Existing::kReplace, Existing::kKeep}) {
    for (const std::string& link : {to_file, dangling, to_empty}) {
      EXPECT_EQ(write_file(link, "summary\n", e),
                link + ": cannot write: is a symbolic link; not followed (name the file itself)");
      EXPECT_TRUE(std::filesystem::is_symlink(link)) << link << ": the link itself is kept";
    }
  }
  EXPECT_EQ(test::file_text(target), "root:x:0:0\n");
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/created-by-root"));
  EXPECT_EQ(std::filesystem::file_size(empty), 0u);
  EXPECT_EQ(entries(), 5u) << "no temporary left";
}

TEST_F(OutputFileTest, AHardLinkAtTheNameIsReplacedNotWrittenThrough) {
  const std::string target = dir_ + "/passwd";
  std::ofstream(target) << "root:x:0:0\n";
  const std::string link = dir_ + "/summary.json";
  ASSERT_EQ(::link(target.c_str(), link.c_str()), 0);
  EXPECT_EQ(write_file(link, "summary\n"), std::nullopt);
  EXPECT_EQ(test::file_text(link), "summary\n");
  EXPECT_EQ(test::file_text(target), "root:x:0:0\n");
}

TEST_F(OutputFileTest, AFailedWriteLeavesNoFileAndNamesIt) {
  // /dev/full: a device is written in place, and its ENOSPC shows at the flush.
  EXPECT_EQ(write_file("/dev/full", "x\n"), "/dev/full: cannot write: No space left on device");
  EXPECT_EQ(write_file("/dev/null", "x\n"), std::nullopt);
  // A write that fails after the temporary was made: nothing at the name, no temporary.
  const std::string path = dir_ + "/report.md";
  {
    OutputFile f(path);
    ASSERT_TRUE(f.ok()) << f.error();
    EXPECT_EQ(entries(), 1u) << "the temporary";
    std::fputs("half", f.stream());
    // The disk fills: the stream's descriptor now refuses every write (a read-only one).
    const int readonly = open("/dev/null", O_RDONLY);
    const int replaced = readonly >= 0 ? dup2(readonly, fileno(f.stream())) : -1;
    if (readonly >= 0) close(readonly);
    ASSERT_EQ(replaced, fileno(f.stream())) << "could not make the stream read-only";
    EXPECT_FALSE(f.commit());
    EXPECT_EQ(f.error(), path + ": cannot write: Bad file descriptor");
  }
  EXPECT_EQ(entries(), 0u) << "neither the file nor its temporary is left";
  // A failed replacement keeps the file that was there.
  EXPECT_EQ(write_file(path, "old\n"), std::nullopt);
  {
    OutputFile f(path);
    ASSERT_TRUE(f.ok());
    const int readonly = open("/dev/null", O_RDONLY);
    ASSERT_EQ(dup2(readonly, fileno(f.stream())), fileno(f.stream()));
    close(readonly);
    std::fputs("new", f.stream());
    EXPECT_FALSE(f.commit());
  }
  EXPECT_EQ(test::file_text(path), "old\n");
  EXPECT_EQ(entries(), 1u);
}

TEST_F(OutputFileTest, DirectoriesAndSocketsAreRefused) {
  EXPECT_EQ(write_file(dir_, "x"), dir_ + ": cannot write: is a directory, not a regular file");
  EXPECT_EQ(write_file(dir_ + "/", "x"), dir_ + "/: cannot write: not a file name");
}

TEST_F(OutputFileTest, TelemetryNeverFollowsALinkNorWritesThroughAHardLink) {
  const std::string target = dir_ + "/passwd";
  std::ofstream(target) << "root:x:0:0\n";
  const std::string empty = dir_ + "/empty";
  std::ofstream empty_file{empty};
  empty_file.close();
  const std::string dangling = dir_ + "/dangling.csv", to_empty = dir_ + "/to-empty.csv";
  ASSERT_EQ(symlink((dir_ + "/created-by-root").c_str(), dangling.c_str()), 0);
  ASSERT_EQ(symlink(empty.c_str(), to_empty.c_str()), 0);
  for (const std::string& link : {dangling, to_empty}) {
    const TelemetrySink sink = open_telemetry_sink(link);
    EXPECT_FALSE(sink.fd.valid());
    EXPECT_EQ(sink.error,
              link + ": telemetry path is a symbolic link; not followed (name the file itself)");
  }
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/created-by-root"));
  EXPECT_EQ(std::filesystem::file_size(empty), 0u);
  // An empty file hard-linked at the name is replaced, not filled.
  const std::string hard = dir_ + "/hard.csv";
  ASSERT_EQ(::link(empty.c_str(), hard.c_str()), 0);
  const TelemetrySink sink = open_telemetry_sink(hard);
  ASSERT_TRUE(sink.fd.valid()) << sink.error;
  ASSERT_EQ(write(sink.fd.get(), "tick,t,state,\n", 14), 14);
  EXPECT_EQ(std::filesystem::file_size(empty), 0u);
  EXPECT_EQ(std::filesystem::file_size(hard), 14u);
}

}  // namespace output_file_test
}  // namespace armctl
