#include "identification/residual_check.h"

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "identification/fit.h"
#include "identification/regressor.h"
#include "identification/theta_fragment.h"
#include "identification/zero_phase.h"

namespace armctl {

namespace {

Eigen::VectorXd joint_theta(const ThetaVector& theta, int joint) {
  Eigen::VectorXd th(6);
  for (int c = 0; c < 6; ++c) th(c) = theta[static_cast<std::size_t>(kJointParameters[joint][c])];
  return th;
}

double rms(const Eigen::VectorXd& x) {
  return x.size() > 0 ? std::sqrt(x.squaredNorm() / static_cast<double>(x.size())) : 0.0;
}

// An orthonormal basis of the columns of [phi, extra].
Eigen::MatrixXd span_of(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& extra) {
  Eigen::MatrixXd a(phi.rows(), phi.cols() + extra.cols());
  a << phi, extra;
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(a);
  return qr.householderQ() * Eigen::MatrixXd::Identity(a.rows(), a.cols());
}

// The share of `whole` (the residual's square) that the columns z explain beyond the span q
// (the regressor's, and the other test's columns), r the residual with q projected out; `coef`
// the coefficients of z.
double unique_share(const Eigen::MatrixXd& q, const Eigen::MatrixXd& z, const Eigen::VectorXd& r,
                    double whole, Eigen::VectorXd& coef) {
  const Eigen::MatrixXd zp = z - q * (q.transpose() * z);
  coef = Eigen::VectorXd::Zero(z.cols());
  if (!(whole > 0.0) || !(zp.norm() > 1e-12 * (z.norm() + 1e-300))) return 0.0;
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(zp);
  coef = qr.solve(r);
  return std::min(1.0, (zp * coef).squaredNorm() / whole);
}

template <typename... Args>
std::string sentence(const char* fmt, Args... args) {
  char s[400];
  std::snprintf(s, sizeof s, fmt, args...);
  return s;
}

void add_warnings(int j, const JointResidual& r, double period_s, std::vector<std::string>& out) {
  const int joint = j + 1;
  const ResidualStructure& f = r.fit;
  if (r.ratio > kMaxResidualToFloor) {
    out.push_back(sentence(
        "joint %d's residual is %.2f times the floor the encoders' resolution explains (%.3g V "
        "rms against %.3g V): the arm has an effect the model (43)-(47) lacks, and theta may "
        "be biased",
        joint, r.ratio, f.rms_V, r.floor.rms_V));
  }
  if (f.ripple_share > kMaxRippleShare) {
    out.push_back(sentence(
        "joint %d's residual is periodic in its angle, %d cycles per revolution (%.2g V "
        "amplitude, %.0f %% of the residual's square): torque ripple or cogging of the motor, "
        "which the model lacks",
        joint, f.ripple_cycles_per_rev, f.ripple_amplitude_V, 100.0 * f.ripple_share));
  }
  const double slow_ratio = r.floor.slow_rms_V > 0.0 ? f.slow_rms_V / r.floor.slow_rms_V : 0.0;
  if (slow_ratio > kMaxSlowToFloor && slow_ratio > r.ratio * kMaxSlowOverElsewhere) {
    out.push_back(sentence(
        "joint %d's residual gathers at low speed: %.3g V rms near its velocity reversals, "
        "%.2f times the floor there (%.2f times elsewhere): breakaway (static, Stribeck) "
        "friction, which the Coulomb terms of (47) lack",
        joint, f.slow_rms_V, slow_ratio, r.ratio));
  }
  if (f.rate_share > kMaxRateShare) {
    out.push_back(sentence(
        "joint %d's residual follows the command's rate du/dt (%.0f %% of the residual's "
        "square): the arm acts on the command %.2g ms (%.1f ticks) late, an amplifier's lag or "
        "an output delay the model lacks",
        joint, 100.0 * f.rate_share, 1e3 * f.delay_s, f.delay_s / period_s));
  }
}

}  // namespace

ResidualStructure residual_structure(const IdentificationData& data, int joint,
                                     const ThetaVector& theta) {
  const JointEquations& e = data.joint[static_cast<std::size_t>(joint)];
  const ResidualColumns& c = data.residual_columns[static_cast<std::size_t>(joint)];
  const Eigen::VectorXd th = joint_theta(theta, joint);
  ResidualStructure s;
  const Eigen::VectorXd resid = e.fu - e.phi * th;
  s.rms_V = rms(resid);
  if (c.slow_fu.size() > 0) s.slow_rms_V = rms(c.slow_fu - c.slow_phi * th);
  if (c.fu_rate.size() != e.fu.size() || e.fu.size() < 7) return s;
  // Each test's columns are judged beyond the regressor and the other test's columns, by the
  // share of the whole residual they alone explain: a ripple the feedback answers also
  // correlates with du/dt, a delay's residual with some line.
  const Eigen::MatrixXd q = span_of(e.phi, Eigen::MatrixXd(e.phi.rows(), 0));
  const Eigen::VectorXd r = resid - q * (q.transpose() * resid);
  const double whole = r.squaredNorm();
  const Eigen::MatrixXd q_rate = span_of(e.phi, c.fu_rate);
  const Eigen::VectorXd r_rate = resid - q_rate * (q_rate.transpose() * resid);
  Eigen::VectorXd coef;
  for (Eigen::Index h = 0; 2 * h + 1 < c.ripple.cols(); ++h) {
    const double share = unique_share(q_rate, c.ripple.middleCols(2 * h, 2), r_rate, whole, coef);
    if (share > s.ripple_share) {
      s.ripple_share = share;
      s.ripple_cycles_per_rev = static_cast<int>(h + 1);
      s.ripple_amplitude_V = coef.norm();
    }
  }
  const Eigen::MatrixXd line =
      s.ripple_cycles_per_rev > 0
          ? Eigen::MatrixXd(c.ripple.middleCols(2 * (Eigen::Index{s.ripple_cycles_per_rev} - 1), 2))
          : Eigen::MatrixXd(e.phi.rows(), 0);
  const Eigen::MatrixXd q_line = span_of(e.phi, line);
  s.rate_share =
      unique_share(q_line, c.fu_rate, resid - q_line * (q_line.transpose() * resid), whole, coef);
  s.delay_s = coef(0);
  return s;
}

std::vector<Telemetry> floor_recording(const std::vector<Telemetry>& runs, const ThetaVector& theta,
                                       double period_s, const IdentificationOptions& opt) {
  const Pair quantum = encoder_quantum(runs);
  const Biquad smooth = butterworth_lowpass(opt.velocity_cutoff_hz, 1.0 / period_s);
  const Eigen::Map<const Eigen::Matrix<double, 12, 1>> th(theta.data());
  std::mt19937_64 rng(opt.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<Telemetry> out;
  for (const Telemetry& run : runs) {
    Telemetry syn = run;
    syn.path = run.path + " (its floor's recording)";
    const std::size_t rows = run.rows.size();
    if (rows < 2) continue;
    // On the grid of the periods the samples were taken in (a loaded loop skips periods, a late
    // tick samples a later one): the motion between two rows interpolated, as the fit fills it.
    std::vector<std::size_t> at(rows);
    for (std::size_t i = 0; i < rows; ++i) {
      const TickRecord& r = run.rows[i];
      const double late = run.has_timing && r.wake_latency_us > 0.0f
                              ? std::floor(r.wake_latency_us * 1e-6 / period_s)
                              : 0.0;
      at[i] =
          static_cast<std::size_t>(r.tick - run.rows.front().tick) + static_cast<std::size_t>(late);
      if (i > 0) at[i] = std::max(at[i], at[i - 1] + 1);
    }
    const std::size_t n = at.back() + 1;
    std::array<std::vector<double>, 2> q, v, a;
    for (std::size_t j = 0; j < 2; ++j) {
      std::vector<double> raw(n);
      for (std::size_t i = 0; i + 1 < rows; ++i) {
        for (std::size_t k = at[i]; k <= at[i + 1]; ++k) {
          const double w = static_cast<double>(k - at[i]) / static_cast<double>(at[i + 1] - at[i]);
          raw[k] = (1.0 - w) * run.rows[i].q[j] + w * run.rows[i + 1].q[j];
        }
      }
      q[j] = filtfilt(smooth, raw);
      v[j] = derivative(q[j], period_s);
      a[j] = derivative(v[j], period_s);
    }
    std::vector<Vec2> drive(n);
    for (std::size_t k = 0; k < n; ++k) {
      drive[k] =
          regressor(Vec2(q[0][k], q[1][k]), Vec2(v[0][k], v[1][k]), Vec2(a[0][k], a[1][k])) * th;
    }
    for (std::size_t i = 0; i < rows; ++i) {
      TickRecord& r = syn.rows[i];
      if (!driven(r.state)) continue;
      const std::size_t k = at[i];
      // The D/A holds u_k from tick k to k + 1: the model's voltage at the middle of that span.
      const Vec2 u = 0.5 * (drive[k] + drive[std::min(k + 1, n - 1)]);
      for (std::size_t j = 0; j < 2; ++j) {
        // Within the D/A's range, as the loop writes it (and as build_equations requires).
        r.u[j] = std::clamp(u(static_cast<Eigen::Index>(j)), -opt.u_max_V[j], opt.u_max_V[j]);
        double x = q[j][k] + opt.encoder_noise_std_rad * noise(rng);
        if (quantum[j] > 0.0) {
          const double lattice = run.rows.front().q[j];  // the run's counts lie on its lattice
          x = lattice + quantum[j] * std::round((x - lattice) / quantum[j]);
        }
        r.q[j] = x;
      }
    }
    out.push_back(std::move(syn));
  }
  return out;
}

ResidualCheck check_residual(const std::vector<Telemetry>& runs, const IdentificationData& data,
                             const ThetaVector& theta, const IdentificationOptions& opt,
                             const Kinematics& kin) {
  ResidualCheck c;
  if (opt.ripple_harmonics <= 0 || data.residual_columns[0].fu_rate.size() == 0) return c;
  IdentificationOptions floor_opt = opt;
  floor_opt.max_condition = std::numeric_limits<double>::infinity();
  IdentificationData floor_data;
  FitResult floor_fit;
  try {
    floor_data = build_equations(floor_recording(runs, theta, data.period_s, opt), floor_opt, kin);
    floor_fit = fit_theta(floor_data, floor_opt);
  } catch (const IdentifyError& e) {
    c.warnings.push_back(std::string("the residual was not checked: its floor's recording ") +
                         "could not be fitted (" + e.what() + ")");
    return c;
  }
  for (int j = 0; j < 2; ++j) {
    JointResidual& r = c.joint[static_cast<std::size_t>(j)];
    r.fit = residual_structure(data, j, theta);
    r.floor = residual_structure(floor_data, j, floor_fit.id.theta);
    r.ratio = r.floor.rms_V > 0.0 ? r.fit.rms_V / r.floor.rms_V : 0.0;
    add_warnings(j, r, data.period_s, c.warnings);
  }
  c.made = true;
  return c;
}

}  // namespace armctl
