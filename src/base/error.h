// The project's exception: every error armctl throws derives from armctl::Error, itself a
// std::runtime_error, so that a catch of std::exception at a program's main still takes all.
// Each room that throws keeps its own classes in <room>/errors.h (hal/errors.h for the HAL),
// derived from Error: a caller that turns a room's refusal of its input into a usage error
// (exit status 2) catches that class; a failure of the system beneath (a file that cannot be
// written, a socket, a system call) is Error or the room's root and exits with status 1.
// The real-time loop throws nothing.
#pragma once

#include <stdexcept>

namespace armctl {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace armctl
