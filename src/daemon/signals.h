// The supervisor's signals: SIGTERM, SIGINT and SIGHUP arrive through a signalfd, read at its
// wake-ups, never in a handler.
#pragma once

#include "base/unique_fd.h"

namespace armctl {

// Blocks SIGTERM, SIGINT and SIGHUP on the calling thread (before any other thread starts, so
// that each inherits the mask) and returns a non-blocking signalfd for them; SIGPIPE is ignored
// (a client gone is a write error, not the end of the daemon).
[[nodiscard]] UniqueFd block_daemon_signals();

struct SignalsRead {
  bool hup = false;     // any number of SIGHUPs: one reload
  int stop_signal = 0;  // the first SIGTERM or SIGINT (0: none)
};

// What is pending on fd, up to 64 signals: a signal storm cannot hold the supervisor there.
[[nodiscard]] SignalsRead read_signals(int fd);

}  // namespace armctl
