// What the commands throw beyond their usage errors (cli/errors.h): a failure of the system
// beneath a command, such as `armctl stream`'s datagram socket, signalfd or poll, or a daemon
// that does not reply (exit status 1).
#pragma once

#include "base/error.h"

namespace armctl {

class CommandError : public Error {
 public:
  using Error::Error;
};

}  // namespace armctl
