#include "identification/validation.h"

#include <cmath>
#include <limits>
#include <map>

#include "identification/regressor.h"
#include "identification/theta_fragment.h"
#include "runtime/offline_sim.h"

namespace armctl {

namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

void predict_voltages(const Config& cfg, const ThetaVector& theta, const Telemetry& run,
                      const IdentificationOptions& opt, Validation& v) {
  IdentificationOptions voltages_only = opt;
  voltages_only.ripple_harmonics = 0;  // the residual's structure is the fit's to test
  const IdentificationData d = build_equations({run}, voltages_only, Kinematics(cfg.model));
  for (int j = 0; j < 2; ++j) {
    const JointEquations& e = d.joint[j];
    Eigen::VectorXd th(6);
    for (int c = 0; c < 6; ++c) th(c) = theta[static_cast<std::size_t>(kJointParameters[j][c])];
    const Eigen::VectorXd err = e.fu - e.phi * th;
    const auto n = static_cast<double>(e.fu.size());
    v.fu_rms_V[j] = std::sqrt(e.fu.squaredNorm() / n);
    v.voltage_nrmse[j] = std::sqrt(err.squaredNorm() / n) / v.fu_rms_V[j];
  }
  v.voltage_rows = static_cast<std::size_t>(d.joint[0].fu.size());
}

// The recorded contouring error by the trajectory's tick (t / T), Running after settle_s.
std::map<long long, double> recorded_contour(const Telemetry& run, double period_s, double settle_s,
                                             Vec2& first_q) {
  std::map<long long, double> ec;
  bool first = true;
  for (const TickRecord& r : run.rows) {
    if (first && driven(r.state)) {
      first_q = Vec2(r.q[0], r.q[1]);
      first = false;
    }
    if (r.state == LoopState::kRunning && r.t_s >= settle_s) {
      ec[std::llround(r.t_s / period_s)] = r.ec_m;
    }
  }
  return ec;
}

}  // namespace

Validation validate_run(const Config& cfg, const ThetaVector& twin_theta, const Telemetry& run,
                        const IdentificationOptions& opt, double settle_s) {
  Validation v;
  predict_voltages(cfg, twin_theta, run, opt, v);
  const double period = cfg.loop.period_s;
  Vec2 first_q = cfg.plant.q0_deg / kRadToDeg;
  const std::map<long long, double> recorded = recorded_contour(run, period, settle_s, first_q);
  if (recorded.empty()) {
    throw IdentifyError(run.path + ": no Running ticks after the settle time of " +
                        std::to_string(settle_s) + " s to compare the contouring error with");
  }
  Config twin = cfg;
  twin.plant.theta = twin_theta;
  twin.plant.q0_deg = first_q * kRadToDeg;
  twin.plant.faults.clear();
  SimulationOptions so;
  so.settle_s = settle_s;
  // The twin runs as long as the recording's trajectory clock, plus any approach before it.
  so.duration_s =
      static_cast<double>(recorded.rbegin()->first) * period + cfg.approach.max_duration_s;
  double ss_rec = 0.0, ss_sim = 0.0, ss_diff = 0.0;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double rec_lo = kInf, rec_hi = -kInf, sim_lo = kInf, sim_hi = -kInf;
  const long long last = recorded.rbegin()->first;
  bool past_end = false;
  const SimulationResult r = run_offline(twin, so, [&](const TickRecord& rec) {
    if (rec.state != LoopState::kRunning || rec.t_s < settle_s || past_end) return;
    const long long k = std::llround(rec.t_s / period);
    if (k > last) past_end = true;
    const auto it = recorded.find(k);
    if (it == recorded.end()) return;
    ss_rec += it->second * it->second;
    ss_sim += rec.ec_m * rec.ec_m;
    ss_diff += (it->second - rec.ec_m) * (it->second - rec.ec_m);
    rec_lo = std::min(rec_lo, it->second), rec_hi = std::max(rec_hi, it->second);
    sim_lo = std::min(sim_lo, rec.ec_m), sim_hi = std::max(sim_hi, rec.ec_m);
    ++v.ticks_compared;
  });
  if (r.start_refusal) v.resimulation = *r.start_refusal;
  if (r.fault != FaultCode::kNone) {
    v.resimulation = std::string("the twin faulted (") + to_string(r.fault) +
                     ") at t = " + std::to_string(r.fault_t_s) + " s";
  }
  if (v.ticks_compared == 0) {
    throw IdentifyError("the re-simulation shares no Running tick with " + run.path +
                        (v.resimulation.empty() ? std::string() : ": " + v.resimulation));
  }
  const auto n = static_cast<double>(v.ticks_compared);
  v.recorded_contour_rms_m = std::sqrt(ss_rec / n);
  v.simulated_contour_rms_m = std::sqrt(ss_sim / n);
  v.contour_difference_rms_m = std::sqrt(ss_diff / n);
  v.recorded_contour_pp_m = rec_hi - rec_lo;
  v.simulated_contour_pp_m = sim_hi - sim_lo;
  v.compared_s = n * period;
  return v;
}

}  // namespace armctl
