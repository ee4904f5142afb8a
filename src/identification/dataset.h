// From telemetry to the identification's linear equations, joint by joint: F u_j = phi_j theta_j
// (theta_j: the six parameters of joint j's equation, identification/regressor.h).
//
// The formulation (docs/identification.md): the measured q, quantised by the encoders, is
// filtered with a zero-phase low-pass (identification/zero_phase.h) and differentiated once for
// qdot; the regressor's acceleration-free split Y = d/dt Ya + Yb is built on (q, qdot), and the
// same zero-phase filter F is applied to u and to every column (parallel filtering), the
// derivative taken of F Ya. No second difference of raw positions is ever formed. u is the ZOH
// output written at each tick, centred on the sample: (u_{k-1} + u_k) / 2.
//
// Only driven ticks (Approaching, Running, Stopping, Holding, Releasing) at every tick count:
// a run is cut into segments where the arm is not driven or ticks are missing, and each
// segment's ends (edge_margin_s) are left out, where the filter has no data on one side.
#pragma once

#include <Eigen/Core>
#include <array>
#include <random>
#include <string>
#include <vector>

#include "analysis/telemetry_read.h"
#include "model/kinematics.h"

namespace armctl {

struct IdentificationOptions {
  double cutoff_hz = 8.0;              // the parallel filter's cut-off (u and the columns) [Hz]
  double velocity_cutoff_hz = 10.0;    // the filter on q before its derivative [Hz]
  double edge_margin_s = 0.5;          // left out at each end of a segment [s]
  double min_segment_s = 2.0;          // shorter driven stretches are not used [s]
  double row_rate_hz = 50.0;           // the filtered equations are kept at this rate [Hz]
  double min_range_deg = 5.0;          // a joint that moves less does not excite the model [deg]
  int min_reversals = 4;               // velocity sign changes per joint (Coulomb terms)
  double reversal_speed_rad_s = 0.05;  // a reversal goes from below -this to above +this
  double max_condition = 200.0;        // of the column-normalised regressor, per joint
  // Joint j's equations are not used where its speed is below this: the quantisation's error
  // gathers at the reversals (few counts per filter window), where the smooth sign of the
  // Coulomb model (47) is also least certain (and a real arm's Stribeck friction lies) [rad/s].
  double min_speed_rad_s = 0.3;
  double slow_window_s = 0.15;  // ... or within this of such a speed (the filters' reach) [s]
  int resolution_draws = 16;    // dithered refits sizing the encoders' share of the errors
  std::uint64_t seed = 1;       // of the dither
  bool instrumental = true;     // the reference's regressor as instrument; false: plain WLS
  // |u_j| of a driven row beyond this is no voltage the D/A wrote: its +-10 V range, or the
  // configuration's limits.u_max_V (armctl identify fit --config) [V].
  std::array<double, 2> u_max_V{10.0, 10.0};
  // The residual's structure tests (identification/residual_check.h) read, per joint, the
  // columns F sin(n q_j), F cos(n q_j) for n = 1..this [cycles/rev], d/dt F u, and the rows
  // left out near slow speeds; 0: none are built, and identify() makes no residual check.
  int ripple_harmonics = 200;
  // White noise on the encoders' angle before quantisation, for the residual's floor (the
  // configuration's plant.noise_std_rad with --config) [rad].
  double encoder_noise_std_rad = 0.0;
};

// How much a set of runs moved each joint.
struct ExcitationStats {
  std::array<double, 2> range_deg{};  // max - min of the filtered q over the segments
  std::array<int, 2> reversals{};     // velocity sign changes (with the hysteresis above)
  std::array<double, 2> max_speed_rad_s{};
  double used_s = 0.0;  // length of the segments used, margins excluded [s]
  std::size_t segments = 0;
};

struct JointEquations {
  Eigen::MatrixXd phi;  // rows x 6: the filtered regressor of this joint's six parameters
  // The same regressor built on the reference instead of the measurement (q_r = h^-1(y_d),
  // filtered and differentiated alike): free of the encoders' quantisation, and of the
  // feedback's answer to it, it is the instrument of the fit (identification/fit.h).
  Eigen::MatrixXd instrument;
  Eigen::VectorXd fu;        // rows: the filtered voltage [V]
  std::vector<int> segment;  // each row's segment (no correlation is assumed across them)
};

// Per joint, what the residual's structure tests read (IdentificationOptions::ripple_harmonics).
struct ResidualColumns {
  Eigen::MatrixXd ripple;    // fitted rows x 2 N: F sin(n q_j), F cos(n q_j), n = 1..N
  Eigen::VectorXd fu_rate;   // fitted rows: d/dt F u [V/s]
  Eigen::MatrixXd slow_phi;  // the rows left out near slow speeds: their regressor,
  Eigen::VectorXd slow_fu;   // and their filtered voltage [V]
};

struct IdentificationData {
  std::array<JointEquations, 2> joint;
  std::array<ResidualColumns, 2> residual_columns;  // empty unless ripple_harmonics > 0
  ExcitationStats stats;
  double period_s = 0.0;           // the loop's period the runs were sampled at [s]
  std::vector<std::string> notes;  // what was left out and why
};

// A further error added to every measured angle: uniform over one quantum, centred (how the
// fit sizes the encoders' share of its standard errors, identification/fit.h).
struct Dither {
  std::mt19937_64* rng = nullptr;
  Pair quantum_rad{};
};

// The bounds of a sample: no arm's joint turns 160 times (and far beyond, a double's step would
// spoil the derivative) [rad]; about 32 years of trajectory time is no run [s].
inline constexpr double kMaxSampleAngle_rad = 1e3;
inline constexpr double kMaxSampleTime_s = 1e9;

// Throws IdentifyError (identification/theta_fragment.h) naming the file and what is missing:
// no q columns, ticks not all written (telemetry.decimation > 1), no driven stretch long enough.
// A driven row that is no sample of the rig is refused naming the file, the line and the
// column (one such row would spread through the filters into every equation): q1, q2, u1, u2,
// yd1, yd2 or t not finite; |q| over kMaxSampleAngle_rad; |u_j| over opt.u_max_V (with the
// written 6 digits' rounding); |t| over kMaxSampleTime_s, or t going back between two
// Running rows (the trajectory clock only runs forward). The period read from t must be a
// loop's period, in [1e-5, 0.1] s (loop.period_s).
// `kin`: the arm's link lengths, for the reference's inverse kinematics.
[[nodiscard]] IdentificationData build_equations(const std::vector<Telemetry>& runs,
                                                 const IdentificationOptions& opt,
                                                 const Kinematics& kin,
                                                 const Dither* dither = nullptr);

// The encoders' resolution as the runs show it: per joint, the smallest non-zero change of the
// measured angle between two rows [rad] (0 if it never changes).
[[nodiscard]] Pair encoder_quantum(const std::vector<Telemetry>& runs);

}  // namespace armctl
