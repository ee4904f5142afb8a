// Signals taken as data instead of in a handler: they are blocked on the calling thread (and so
// in every thread it starts later, which inherit the mask) and read from a signalfd, so that a
// program stops where stopping is safe and one poll() can wait for them beside its sockets.
#pragma once

#include <chrono>
#include <csignal>
#include <initializer_list>

#include "base/unique_fd.h"

namespace armctl {

// Blocks `signals` on the calling thread and returns a non-blocking, close-on-exec signalfd
// for them (invalid if signalfd failed). The mask before is stored in *previous if given.
[[nodiscard]] UniqueFd block_signals_to_fd(std::initializer_list<int> signals,
                                           sigset_t* previous = nullptr);

// The number of the next signal pending on a signalfd, or 0 if none is.
[[nodiscard]] int take_signal(int signal_fd);

// SIGINT and SIGTERM, the signals that ask a program to stop, for as long as it lives.
class StopSignals {
 public:
  // What the destructor does with the mask: the one before back (a signal pending then is
  // delivered and acts as by default), or the signals left blocked (the program is ending).
  enum class AtEnd { kRestoreMask, kKeepBlocked };
  // Throws std::runtime_error if the signalfd cannot be made.
  explicit StopSignals(AtEnd at_end = AtEnd::kRestoreMask);
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;
  ~StopSignals();

  [[nodiscard]] int fd() const { return fd_.get(); }
  // The signal taken (SIGINT or SIGTERM), or 0 if none was pending.
  [[nodiscard]] int take() const { return take_signal(fd_.get()); }
  // Waits up to timeout for one; the signal taken, or 0 if none came.
  [[nodiscard]] int wait(std::chrono::nanoseconds timeout) const;

 private:
  sigset_t previous_{};
  AtEnd at_end_;
  UniqueFd fd_;
};

}  // namespace armctl
