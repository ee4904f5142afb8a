// What the control socket's client throws: the daemon's socket that does not connect, a send
// that fails, no reply in time, a connection closed before the reply line.
#pragma once

#include "base/error.h"

namespace armctl {

class ClientError : public Error {
 public:
  using Error::Error;
};

}  // namespace armctl
