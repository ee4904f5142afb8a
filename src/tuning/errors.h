// What the tuning room throws: a bad gain space, a bad fragment, a merge that does not take.
// The text names the flag or the key and what was expected; `armctl tune` turns it into a
// usage error (exit status 2).
#pragma once

#include "base/error.h"

namespace armctl {

class TuneError : public Error {
 public:
  using Error::Error;
};

}  // namespace armctl
