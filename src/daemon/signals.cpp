#include "daemon/signals.h"

#include "base/stop_signals.h"

namespace armctl {

UniqueFd block_daemon_signals() {
  UniqueFd fd = block_signals_to_fd({SIGTERM, SIGINT, SIGHUP});
  signal(SIGPIPE, SIG_IGN);
  return fd;
}

SignalsRead read_signals(int fd) {
  SignalsRead out;
  int taken = 0;
  for (int i = 0; i < 64 && (taken = take_signal(fd)) != 0; ++i) {
    if (taken == SIGHUP) {
      out.hup = true;
    } else if (out.stop_signal == 0) {
      out.stop_signal = taken;
    }
  }
  return out;
}

}  // namespace armctl
