// The supervisor's signals (daemon/signals.h), on a thread of their own so that the rest of the
// suite keeps its signal mask: they arrive through the signalfd, SIGHUPs fold into one.
#include <gtest/gtest.h>
#include <unistd.h>

#include <csignal>
#include <thread>

#include "daemon/signals.h"

namespace armctl {
namespace daemon_signals_test {

TEST(DaemonSignals, BlockedSignalsAreReadFromTheFdHupsFoldedFirstStopKept) {
  SignalsRead before{}, got{};
  bool fd_ok = false;
  std::thread t([&] {
    const UniqueFd fd = block_daemon_signals();
    fd_ok = fd.valid();
    if (!fd_ok) return;
    before = read_signals(fd.get());
    // Thread-directed, so that no other thread of the suite is asked to take them; blocked,
    // they stay pending for the signalfd (and terminate nothing).
    const pid_t pid = getpid(), tid = gettid();
    for (const int sig : {SIGHUP, SIGINT, SIGTERM}) tgkill(pid, tid, sig);
    got = read_signals(fd.get());
  });
  t.join();
  ASSERT_TRUE(fd_ok);
  EXPECT_FALSE(before.hup);
  EXPECT_EQ(before.stop_signal, 0);
  EXPECT_TRUE(got.hup);
  // Pending standard signals are delivered lowest number first: SIGHUP (1), SIGINT (2), SIGTERM.
  EXPECT_EQ(got.stop_signal, SIGINT);
}

}  // namespace daemon_signals_test
}  // namespace armctl
