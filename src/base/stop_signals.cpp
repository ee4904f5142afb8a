#include "base/stop_signals.h"

#include <poll.h>
#include <pthread.h>
#include <sys/signalfd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>

#include "base/error.h"

namespace armctl {

UniqueFd block_signals_to_fd(std::initializer_list<int> signals, sigset_t* previous) {
  sigset_t mask;
  sigemptyset(&mask);
  for (const int s : signals) sigaddset(&mask, s);
  pthread_sigmask(SIG_BLOCK, &mask, previous);
  return UniqueFd(signalfd(-1, &mask, SFD_CLOEXEC | SFD_NONBLOCK));
}

int take_signal(int signal_fd) {
  signalfd_siginfo info{};
  if (read(signal_fd, &info, sizeof info) != static_cast<ssize_t>(sizeof info)) return 0;
  return static_cast<int>(info.ssi_signo);
}

StopSignals::StopSignals(AtEnd at_end)
    : at_end_(at_end), fd_(block_signals_to_fd({SIGINT, SIGTERM}, &previous_)) {
  if (!fd_.valid()) throw Error(std::string("signalfd: ") + std::strerror(errno));
}

StopSignals::~StopSignals() {
  if (at_end_ == AtEnd::kRestoreMask) pthread_sigmask(SIG_SETMASK, &previous_, nullptr);
}

int StopSignals::wait(std::chrono::nanoseconds timeout) const {
  pollfd p{fd_.get(), POLLIN, 0};
  const auto ns = std::max<std::int64_t>(timeout.count(), 0);
  const timespec ts{static_cast<time_t>(ns / 1'000'000'000), static_cast<long>(ns % 1'000'000'000)};
  if (ppoll(&p, 1, &ts, nullptr) <= 0) return 0;
  return take();
}

}  // namespace armctl
