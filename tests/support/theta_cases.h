// Thetas that are no arm, shared by the model's check (model/physical_theta.h) and the
// configuration's refusal of them.
#pragma once

#include "model/rig_params.h"

namespace armctl::test {

// Table 1 with theta_5 = 0.2: every entry positive, but det M-bar (44) < 0 at q2 = 0 (and > 0
// at q2 = 180 deg).
inline ThetaVector det_negative_at_zero() {
  ThetaVector t = kPaperTheta;
  t[4] = 0.2;
  return t;
}

}  // namespace armctl::test
