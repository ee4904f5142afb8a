// A mistake on the command line found after parsing (a bad combination of flags, a file that
// does not load): exit status 2, like CLI11's own errors.
#pragma once

#include "base/error.h"

namespace armctl {

class UsageError : public Error {
 public:
  using Error::Error;
};

}  // namespace armctl
