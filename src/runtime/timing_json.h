// A timing summary as JSON: status, run summaries and reports print it the same way.
#pragma once

#include "base/json.h"
#include "runtime/histogram.h"

namespace armctl {

// {min, mean, p50, p99, p999, max, samples} [us].
[[nodiscard]] Json timing_json(const TimingSummary& s);

}  // namespace armctl
