// What the scope room throws. ScopeError: the daemon's stream, the page's listening socket, the
// token file (the scope stops, exit status 1). GainsError: an apply of edited gains refused
// before anything was written or sent (the text is for the page).
#pragma once

#include "base/error.h"

namespace armctl::scope {

class ScopeError : public Error {
 public:
  using Error::Error;
};

class GainsError : public ScopeError {
 public:
  using ScopeError::ScopeError;
};

}  // namespace armctl::scope
