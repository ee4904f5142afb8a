// Weighted least squares for theta from the filtered equations (identification/dataset.h), with
// each parameter's standard error, the regressor's condition number, the refusals of data that
// cannot identify the model, and the physical-consistency checks.
//
// The two joints' equations share no parameter, so the stacked problem is block diagonal: each
// joint's block is solved by SVD on its column-normalised regressor (columns scaled to unit RMS,
// so the condition number does not depend on the parameters' units), and joint j's equations
// are weighted by 1 / sigma_j, its residual's standard deviation. The weights set the
// covariance; with no parameter shared they cannot move an estimate.
//
// The standard errors allow for the residual's correlation in time (the rows are filtered, and
// kept at a rate above the filter's band): the Newey-West estimate of the covariance, with
// Bartlett weights over a lag of three filter time constants, within each segment.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "identification/dataset.h"
#include "identification/residual_check.h"
#include "identification/theta_fragment.h"

namespace armctl {

struct JointFit {
  double condition_number = 0.0;  // of the column-normalised regressor
  double residual_rms_V = 0.0;    // of F u - phi theta
  double fu_rms_V = 0.0;          // of F u
  double weight = 0.0;            // 1 / residual's standard deviation [1/V]
  std::size_t rows = 0;
};

struct FitResult {
  IdentifiedTheta id;
  std::array<JointFit, 2> joint;
  ExcitationStats stats;
  std::vector<std::string> notes;
  ResidualCheck residual;  // made by identify() (identification/residual_check.h)
};

// Throws IdentifyError naming what the data lacks: a joint that does not move
// (opt.min_range_deg), too few velocity reversals for the Coulomb terms (opt.min_reversals), a
// parameter whose column is zero, a condition number over opt.max_condition (with the
// parameters of the weakest direction).
[[nodiscard]] FitResult fit_theta(const IdentificationData& data, const IdentificationOptions& opt);

// The whole identification: the equations of the runs (build_equations), the fit, and the
// encoders' share of the standard errors: opt.resolution_draws refits with every angle further
// dithered by a uniform error of one quantum (encoder_quantum); the mean square of their
// deviations from the fit is added to each parameter's Newey-West variance. (A quantised angle's
// error is no white noise, and over a periodic run it repeats: the residual alone does not see
// how far it can move the estimate.) Then the residual against its floor and its structure
// tests (identification/residual_check.h, unless opt.ripple_harmonics is 0): their warnings
// join id.warnings (id.consistent stays the physical checks').
[[nodiscard]] FitResult identify(const std::vector<Telemetry>& runs,
                                 const IdentificationOptions& opt, const Kinematics& kin);

// The physical-consistency checks of a theta (model/physical_theta.h): every parameter positive,
// M-bar (44) positive definite at every q2. What fails, one sentence each.
[[nodiscard]] std::vector<std::string> consistency_warnings(const ThetaVector& theta);

}  // namespace armctl
