#include "daemon/signals.h"

#include <pthread.h>
#include <sys/signalfd.h>

#include <csignal>

namespace armctl {

UniqueFd block_daemon_signals() {
  sigset_t mask;
  sigemptyset(&mask);
  sigaddset(&mask, SIGTERM);
  sigaddset(&mask, SIGINT);
  sigaddset(&mask, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &mask, nullptr);
  signal(SIGPIPE, SIG_IGN);
  return UniqueFd(signalfd(-1, &mask, SFD_CLOEXEC | SFD_NONBLOCK));
}

SignalsRead read_signals(int fd) {
  SignalsRead out;
  signalfd_siginfo si{};
  for (int i = 0; i < 64 && read(fd, &si, sizeof si) == static_cast<ssize_t>(sizeof si); ++i) {
    if (si.ssi_signo == SIGHUP) {
      out.hup = true;
    } else if (out.stop_signal == 0) {
      out.stop_signal = static_cast<int>(si.ssi_signo);
    }
  }
  return out;
}

}  // namespace armctl
