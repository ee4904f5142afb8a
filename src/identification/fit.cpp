#include "identification/fit.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "identification/regressor.h"
#include "model/physical_theta.h"

namespace armctl {

namespace {

template <typename... Args>
std::string format(const char* fmt, Args... args) {
  char s[320];
  std::snprintf(s, sizeof s, fmt, args...);
  return s;
}

// The joint's Coulomb pair: theta_9, theta_10 for joint 1, theta_11, theta_12 for joint 2.
void refuse_poor_excitation(const ExcitationStats& st, const IdentificationOptions& opt) {
  for (int j = 0; j < 2; ++j) {
    const std::string joint = "joint " + std::to_string(j + 1);
    if (st.range_deg[j] < opt.min_range_deg) {
      throw IdentifyError(joint + " does not move enough: " +
                          format("its range over the runs is %.2f deg (at least %g deg is needed "
                                 "to identify the model)",
                                 st.range_deg[j], opt.min_range_deg));
    }
    if (st.reversals[j] < opt.min_reversals) {
      const int pos = kJointParameters[j][4];
      throw IdentifyError(joint + "'s velocity changes sign " + std::to_string(st.reversals[j]) +
                          " time(s) beyond +-" +
                          format("%g rad/s (at least %d are needed to tell its Coulomb ",
                                 opt.reversal_speed_rad_s, opt.min_reversals) +
                          "terms " + theta_name(pos) + " (qdot > 0) and " + theta_name(pos + 1) +
                          " (qdot < 0))");
    }
  }
}

// The two parameters with the largest weight in the direction the data excites least.
std::string weakest_direction(const Eigen::VectorXd& v, int joint) {
  int a = 0, b = 1;
  if (std::abs(v(b)) > std::abs(v(a))) std::swap(a, b);
  for (int c = 2; c < 6; ++c) {
    if (std::abs(v(c)) > std::abs(v(a))) {
      b = a;
      a = c;
    } else if (std::abs(v(c)) > std::abs(v(b))) {
      b = c;
    }
  }
  return std::string(theta_name(kJointParameters[joint][a])) + " from " +
         theta_name(kJointParameters[joint][b]);
}

// sum over lags l <= L of w_l (g_t g_{t-l}' + g_{t-l} g_t'), t and t - l in one segment.
Eigen::MatrixXd newey_west(const Eigen::MatrixXd& g, const std::vector<int>& segment, int lag) {
  Eigen::MatrixXd s = g.transpose() * g;
  const Eigen::Index n = g.rows();
  for (int l = 1; l <= lag && l < n; ++l) {
    const double w = 1.0 - static_cast<double>(l) / (lag + 1);
    Eigen::MatrixXd acc = Eigen::MatrixXd::Zero(g.cols(), g.cols());
    for (Eigen::Index t = l; t < n; ++t) {
      if (segment[static_cast<std::size_t>(t)] != segment[static_cast<std::size_t>(t - l)])
        continue;
      acc += g.row(t).transpose() * g.row(t - l);
    }
    s += w * (acc + acc.transpose());
  }
  return s;
}

JointFit fit_joint(const JointEquations& e, int joint, const IdentificationOptions& opt,
                   FitResult& out) {
  const Eigen::Index n = e.phi.rows();
  if (n < 60) {
    throw IdentifyError("joint " + std::to_string(joint + 1) + " moves faster than " +
                        format("%g rad/s, away from its reversals, in %td rows only (at least 60 "
                               "are needed)",
                               opt.min_speed_rad_s, static_cast<std::ptrdiff_t>(n)));
  }
  Eigen::VectorXd scale(6);
  for (int c = 0; c < 6; ++c) {
    scale(c) = e.phi.col(c).norm() / std::sqrt(static_cast<double>(n));
    if (!(scale(c) > 1e-12)) {
      throw IdentifyError(std::string("the data does not excite ") +
                          theta_name(kJointParameters[joint][c]) +
                          ": its regressor column is zero");
    }
  }
  const Eigen::MatrixXd x = e.phi * scale.cwiseInverse().asDiagonal();
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(x, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd& sv = svd.singularValues();
  JointFit f;
  f.rows = static_cast<std::size_t>(n);
  f.condition_number = sv(0) / sv(5);
  if (!(f.condition_number <= opt.max_condition)) {
    throw IdentifyError("joint " + std::to_string(joint + 1) +
                        "'s regressor has condition number " +
                        format("%.4g (the limit is %g): the data does not tell ",
                               f.condition_number, opt.max_condition) +
                        weakest_direction(svd.matrixV().col(5), joint) + " apart");
  }
  // Least squares: beta = X^+ F u. With the instrument W (the reference's regressor, scaled
  // alike): beta = (W'X)^-1 W' F u, consistent although X carries the quantisation's error.
  const Eigen::MatrixXd w =
      opt.instrumental ? Eigen::MatrixXd(e.instrument * scale.cwiseInverse().asDiagonal()) : x;
  const Eigen::MatrixXd wtx = w.transpose() * x;
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(wtx);
  const Eigen::VectorXd beta = opt.instrumental ? Eigen::VectorXd(lu.solve(w.transpose() * e.fu))
                                                : Eigen::VectorXd(svd.solve(e.fu));
  const Eigen::VectorXd theta = beta.cwiseQuotient(scale);
  const Eigen::VectorXd resid = e.fu - e.phi * theta;
  f.residual_rms_V = std::sqrt(resid.squaredNorm() / static_cast<double>(n));
  f.fu_rms_V = std::sqrt(e.fu.squaredNorm() / static_cast<double>(n));
  f.weight = 1.0 / std::sqrt(resid.squaredNorm() / static_cast<double>(n - 6));
  // Newey-West sandwich: (W'X)^-1 S (X'W)^-1 with S of the scores w_t e_t.
  const Eigen::MatrixXd bread = lu.inverse();
  const Eigen::MatrixXd g = w.array().colwise() * resid.array();
  const int lag = static_cast<int>(std::ceil(3.0 * opt.row_rate_hz / opt.cutoff_hz));
  const Eigen::MatrixXd cov_beta = bread * newey_west(g, e.segment, lag) * bread.transpose();
  for (int c = 0; c < 6; ++c) {
    const int p = kJointParameters[joint][c];
    out.id.theta[static_cast<std::size_t>(p)] = theta(c);
    out.id.std_error[static_cast<std::size_t>(p)] = std::sqrt(cov_beta(c, c)) / scale(c);
  }
  return f;
}

}  // namespace

std::vector<std::string> consistency_warnings(const ThetaVector& th) {
  return physical_theta_problems(th);
}

FitResult fit_theta(const IdentificationData& data, const IdentificationOptions& opt) {
  refuse_poor_excitation(data.stats, opt);
  FitResult r;
  r.stats = data.stats;
  r.notes = data.notes;
  for (int j = 0; j < 2; ++j) r.joint[j] = fit_joint(data.joint[j], j, opt, r);
  r.id.condition_number = std::max(r.joint[0].condition_number, r.joint[1].condition_number);
  r.id.rows = std::min(r.joint[0].rows, r.joint[1].rows);
  r.id.warnings = consistency_warnings(r.id.theta);
  r.id.consistent = r.id.warnings.empty();
  return r;
}

FitResult identify(const std::vector<Telemetry>& runs, const IdentificationOptions& opt,
                   const Kinematics& kin) {
  const IdentificationData data = build_equations(runs, opt, kin);
  FitResult r = fit_theta(data, opt);
  r.residual = check_residual(runs, data, r.id.theta, opt, kin);
  r.id.warnings.insert(r.id.warnings.end(), r.residual.warnings.begin(), r.residual.warnings.end());
  for (int j = 0; j < 2; ++j) {
    r.id.residual_rms_V[j] = r.residual.joint[j].fit.rms_V;
    r.id.residual_floor_V[j] = r.residual.joint[j].floor.rms_V;
  }
  const Pair quantum = encoder_quantum(runs);
  if (opt.resolution_draws <= 0 || (quantum[0] == 0.0 && quantum[1] == 0.0)) return r;
  std::mt19937_64 rng(opt.seed);
  const Dither dither{&rng, quantum};
  ThetaVector spread{};
  IdentificationOptions draw_opt = opt;
  draw_opt.max_condition = std::numeric_limits<double>::infinity();
  draw_opt.ripple_harmonics = 0;
  for (int d = 0; d < opt.resolution_draws; ++d) {
    const FitResult again = fit_theta(build_equations(runs, draw_opt, kin, &dither), draw_opt);
    for (std::size_t k = 0; k < 12; ++k) {
      const double dev = again.id.theta[k] - r.id.theta[k];
      spread[k] += dev * dev / opt.resolution_draws;
    }
  }
  for (std::size_t k = 0; k < 12; ++k) {
    r.id.std_error[k] = std::sqrt(r.id.std_error[k] * r.id.std_error[k] + spread[k]);
  }
  return r;
}

}  // namespace armctl
