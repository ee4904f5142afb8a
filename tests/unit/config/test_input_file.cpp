// Files a person names are read only if regular, without blocking, and within a byte limit
// (config/input_file.h): a FIFO, a device, a directory, a socket, or a symlink to one of them
// is refused at once with what it is; a regular file too large is refused for its size.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>
#include <string>

#include "config/config.h"
#include "config/input_file.h"

namespace armctl {
namespace {

class InputFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/armctl-input-XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string dir_;
};

// The read must return at once: run it on another thread and fail (not hang) if it blocks (60 s:
// far beyond any machine's slowness, and a blocked read never returns).
std::string error_within_60_s(const std::string& path) {
  auto done = std::async(std::launch::async, [path] {
    std::string error;
    const auto text = read_input_file(path, kMaxConfigBytes, "config file", error);
    return text ? std::string("read ") + std::to_string(text->size()) + " bytes" : error;
  });
  if (done.wait_for(std::chrono::seconds(60)) != std::future_status::ready) {
    ADD_FAILURE() << path << ": the read blocked";
    std::_Exit(1);  // the blocked thread cannot be joined
  }
  return done.get();
}

TEST_F(InputFileTest, AFifoIsRefusedWithoutBlocking) {
  const std::string fifo = dir_ + "/f";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_EQ(error_within_60_s(fifo), fifo + ": config file is a FIFO, not a regular file");
  // Through a symlink too: what it points to is what counts.
  const std::string link = dir_ + "/link.yaml";
  ASSERT_EQ(symlink(fifo.c_str(), link.c_str()), 0);
  EXPECT_EQ(error_within_60_s(link), link + ": config file is a FIFO, not a regular file");
}

TEST_F(InputFileTest, DevicesDirectoriesAndSocketsAreRefused) {
  EXPECT_EQ(error_within_60_s("/dev/zero"),
            "/dev/zero: config file is a character device, not a regular file");
  EXPECT_EQ(error_within_60_s("/dev/null"),
            "/dev/null: config file is a character device, not a regular file");
  EXPECT_EQ(error_within_60_s(dir_), dir_ + ": config file is a directory, not a regular file");
  const std::string sock = dir_ + "/s";
  const int fd = socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", sock.c_str());
  EXPECT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  EXPECT_EQ(error_within_60_s(sock), sock + ": config file is a socket, not a regular file");
  close(fd);
}

TEST_F(InputFileTest, ARegularFileAndASymlinkToOneAreRead) {
  const std::string file = dir_ + "/c.yaml";
  std::ofstream(file) << "loop: {}\n";
  EXPECT_EQ(error_within_60_s(file), "read 9 bytes");
  const std::string link = dir_ + "/l.yaml";
  ASSERT_EQ(symlink(file.c_str(), link.c_str()), 0);
  EXPECT_EQ(error_within_60_s(link), "read 9 bytes");
}

TEST_F(InputFileTest, TheLimitIsExactAndMissingFilesSayWhy) {
  const std::string file = dir_ + "/big";
  std::ofstream(file) << std::string(100, 'x');
  std::string error;
  EXPECT_TRUE(read_input_file(file, 100, "file", error));
  EXPECT_FALSE(read_input_file(file, 99, "file", error));
  EXPECT_EQ(error,
            file + ": file is 100 bytes, more than the limit of 99 (is this the right file?)");
  EXPECT_FALSE(read_input_file(dir_ + "/none", 99, "file", error));
  EXPECT_EQ(error, dir_ + "/none: cannot open file: No such file or directory");
  EXPECT_FALSE(read_input_file(std::string("a\0b", 3), 99, "file", error));
  EXPECT_EQ(error, "a\\x00b: file: the path holds a NUL byte");
}

// The daemon's own loader goes through it: a FIFO as the config is refused, never waited on.
TEST_F(InputFileTest, LoadConfigRefusesAFifo) {
  const std::string fifo = dir_ + "/sim.yaml";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  auto done = std::async(std::launch::async, [fifo] { return load_config(fifo); });
  ASSERT_EQ(done.wait_for(std::chrono::seconds(60)), std::future_status::ready);
  const ConfigResult r = done.get();
  EXPECT_FALSE(r.config);
  ASSERT_EQ(r.errors.size(), 1u);
  EXPECT_EQ(r.errors[0], fifo + ": config file is a FIFO, not a regular file");
}

TEST(Printable, EscapesWhatCouldForgeALogLine) {
  EXPECT_EQ(printable("plain/path.yaml"), "plain/path.yaml");
  EXPECT_EQ(printable("a\nFAULT: forged"), "a\\nFAULT: forged");
  EXPECT_EQ(printable("\x1b[31mred"), "\\x1b[31mred");
  EXPECT_EQ(printable("tab\there\\"), "tab\\there\\\\");
  EXPECT_EQ(printable("caf\xc3\xa9"), "caf\xc3\xa9") << "UTF-8 stays readable";
  EXPECT_EQ(printable(std::string("\x7f\0", 2)), "\\x7f\\x00");
}

}  // namespace
}  // namespace armctl
