// What the runtime room throws at set-up, before the loop runs or after it stopped: a telemetry
// file that cannot be opened, kept or written. The loop itself throws nothing.
#pragma once

#include "base/error.h"

namespace armctl {

class TelemetryError : public Error {
 public:
  using Error::Error;
};

}  // namespace armctl
