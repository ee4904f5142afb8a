// The columns the residual's structure tests read (identification/residual_check.h), built per
// segment from the same filtered signals as the fit's equations (identification/dataset.h), so
// that they carry the parallel filter F as the residual does.
#pragma once

#include <array>
#include <vector>

#include "identification/dataset.h"
#include "identification/zero_phase.h"

namespace armctl {

// One joint's signals over a segment, every tick, and the ticks its rows were taken at.
struct SegmentJoint {
  const std::vector<double>& qf;                     // the filtered angle [rad]
  const std::vector<double>& fu;                     // F u [V]
  const std::array<std::vector<double>, 6>& column;  // the joint's filtered regressor
  const std::vector<std::size_t>& fitted;            // the ticks of the fitted rows
  const std::vector<std::size_t>& slow;              // ... of the rows left out near slow speeds
};

// Appends the segment's rows to `out`: F sin(n q_j), F cos(n q_j) for n = 1..harmonics and
// d/dt F u at the fitted ticks; the regressor and F u at the slow ones.
void append_residual_columns(const SegmentJoint& s, const Biquad& f, double dt, int harmonics,
                             ResidualColumns& out);

}  // namespace armctl
