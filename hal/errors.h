// What the HAL's set-up throws (construct, open, configure): a device that does not open, a
// channel the board lacks, a backend this build has not. read() and write() throw nothing.
#pragma once

#include "base/error.h"

namespace armctl {

class HalError : public Error {
 public:
  using Error::Error;
};

}  // namespace armctl
