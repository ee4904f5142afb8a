// What the analysis room throws about its input: a telemetry file that is not armctl's, a
// daemon summary that does not read. `armctl report` turns it into a usage error (exit status
// 2); a report file that cannot be written is armctl::Error (exit status 1).
#pragma once

#include "base/error.h"

namespace armctl {

class AnalysisError : public Error {
 public:
  using Error::Error;
};

}  // namespace armctl
