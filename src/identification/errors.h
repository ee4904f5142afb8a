// What the identification room throws: data that cannot identify the arm (a joint that does
// not move, a run without Running ticks), a design without a feasible excitation, a theta
// fragment or a merge that does not take. The text names the run, the key or the joint;
// `armctl identify` prints it (exit status 1), a fragment given on the command line is a usage
// error (exit status 2).
#pragma once

#include "base/error.h"

namespace armctl {

class IdentifyError : public Error {
 public:
  using Error::Error;
};

}  // namespace armctl
