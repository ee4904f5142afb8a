#include "identification/dataset.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>

#include "identification/regressor.h"
#include "identification/residual_columns.h"
#include "identification/theta_fragment.h"
#include "identification/zero_phase.h"

namespace armctl {

namespace {

constexpr double kDefaultPeriod_s = 1e-3;
// Up to this many ticks missing between two rows are filled; a longer gap cuts the run.
constexpr std::uint64_t kMaxFilledTicks = 10;

// The loop's period from the trajectory clock: t advances by T per Running tick.
double period_of(const Telemetry& run, std::vector<std::string>& notes) {
  std::vector<double> steps;
  for (std::size_t i = 1; i < run.rows.size(); ++i) {
    const TickRecord& a = run.rows[i - 1];
    const TickRecord& b = run.rows[i];
    if (a.state == LoopState::kRunning && b.state == LoopState::kRunning && b.tick == a.tick + 1) {
      steps.push_back(b.t_s - a.t_s);
    }
  }
  if (steps.empty()) {
    notes.push_back(run.path + ": no Running ticks to read the period from; 1 ms assumed");
    return kDefaultPeriod_s;
  }
  std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2),
                   steps.end());
  return steps[steps.size() / 2];
}

// The period a row's sample was taken in: its tick, plus the whole periods its wake-up was late
// by. A late tick keeps its index (runtime/periodic_loop.cpp) but reads the encoders, and writes
// the D/A, that many periods on: the arm moved on under the held output in between.
std::uint64_t sample_period(const Telemetry& run, const TickRecord& r, double dt) {
  if (!run.has_timing || !(r.wake_latency_us > 0.0f)) return r.tick;
  return r.tick + static_cast<std::uint64_t>(std::floor(r.wake_latency_us * 1e-6 / dt));
}

// [first, last) row ranges of driven ticks, at most kMaxFilledTicks periods without a sample
// between two rows; `filled` counts those periods inside the ranges, `breaks` the gaps that end
// one.
std::vector<std::pair<std::size_t, std::size_t>> driven_stretches(const Telemetry& run, double dt,
                                                                  std::size_t& filled,
                                                                  std::size_t& breaks) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  std::size_t i = 0;
  while (i < run.rows.size()) {
    if (!driven(run.rows[i].state)) {
      ++i;
      continue;
    }
    std::size_t j = i + 1;
    while (j < run.rows.size() && driven(run.rows[j].state)) {
      const std::uint64_t a = sample_period(run, run.rows[j - 1], dt);
      const std::uint64_t b = sample_period(run, run.rows[j], dt);
      if (b <= a || b - a > kMaxFilledTicks + 1) break;
      filled += b - a - 1;
      ++j;
    }
    if (j < run.rows.size() && driven(run.rows[j].state)) ++breaks;
    out.emplace_back(i, j);
    i = j;
  }
  return out;
}

// A stretch on the grid of the periods its samples were taken in (sample_period): periods
// without a sample (the loop skipped them, woke late, or the writer dropped rows) are filled, q
// and y_d linearly between their neighbours and u held, as the D/A held it.
struct TickGrid {
  std::array<std::vector<double>, 2> q, u, yd;
  Vec2 q_first = Vec2::Zero();
};

TickGrid tick_grid(const Telemetry& run, std::size_t first, std::size_t last, double dt) {
  const std::uint64_t t0 = sample_period(run, run.rows[first], dt);
  const auto n = static_cast<std::size_t>(sample_period(run, run.rows[last - 1], dt) - t0 + 1);
  TickGrid g;
  for (std::size_t j = 0; j < 2; ++j) {
    g.q[j].resize(n);
    g.u[j].resize(n);
    g.yd[j].resize(n);
    g.q_first(static_cast<Eigen::Index>(j)) = run.rows[first].q[j];
  }
  for (std::size_t r = first; r < last; ++r) {
    const TickRecord& a = run.rows[r];
    const auto k = static_cast<std::size_t>(sample_period(run, a, dt) - t0);
    const std::size_t span =
        r + 1 < last ? static_cast<std::size_t>(sample_period(run, run.rows[r + 1], dt) - t0 - k)
                     : 1;
    const TickRecord& b = r + 1 < last ? run.rows[r + 1] : a;
    for (std::size_t m = 0; m < span; ++m) {
      const double w = static_cast<double>(m) / static_cast<double>(span);
      for (std::size_t j = 0; j < 2; ++j) {
        g.q[j][k + m] = (1.0 - w) * a.q[j] + w * b.q[j];
        g.yd[j][k + m] = (1.0 - w) * a.yd[j] + w * b.yd[j];
        g.u[j][k + m] = a.u[j];
      }
    }
  }
  return g;
}

// Velocity reversals with hysteresis: from below -v to above +v or back.
int reversals(const std::vector<double>& v, double threshold) {
  int sign = 0, count = 0;
  for (const double x : v) {
    const int s = x > threshold ? 1 : (x < -threshold ? -1 : 0);
    if (s != 0 && sign != 0 && s != sign) ++count;
    if (s != 0) sign = s;
  }
  return count;
}

// Per sample: is |v| below `speed` anywhere within `reach` samples of it?
std::vector<bool> near_slow(const std::vector<double>& v, double speed, std::size_t reach) {
  const std::size_t n = v.size();
  std::vector<bool> out(n, false);
  std::ptrdiff_t last = -1 - static_cast<std::ptrdiff_t>(reach);
  for (std::size_t k = 0; k < n; ++k) {
    if (std::abs(v[k]) < speed) last = static_cast<std::ptrdiff_t>(k);
    out[k] = static_cast<std::ptrdiff_t>(k) - last <= static_cast<std::ptrdiff_t>(reach);
  }
  std::ptrdiff_t next = static_cast<std::ptrdiff_t>(n + reach) + 1;
  for (std::size_t k = n; k-- > 0;) {
    if (std::abs(v[k]) < speed) next = static_cast<std::ptrdiff_t>(k);
    if (next - static_cast<std::ptrdiff_t>(k) <= static_cast<std::ptrdiff_t>(reach)) out[k] = true;
  }
  return out;
}

using Columns = std::array<std::array<std::vector<double>, 6>, 2>;

// One segment's filtered signals: per joint, the six columns on the measurement and on the
// reference, and the voltage.
struct SegmentSignals {
  Columns column, instrument;
  std::array<std::vector<double>, 2> fu;
  // Whether a row lies within the filter's reach of a speed below min_speed_rad_s.
  std::array<std::vector<bool>, 2> slow;
  std::array<std::vector<double>, 2> qf;  // the filtered angles [rad]
};

// The filtered columns d/dt F Ya + F Yb on the joint angles q (per joint, a segment long).
Columns filtered_columns(const std::array<std::vector<double>, 2>& q, const Biquad& f,
                         const Biquad& fq, double dt, std::array<std::vector<double>, 2>* qf_out,
                         std::array<std::vector<double>, 2>* v_out) {
  const std::size_t n = q[0].size();
  std::array<std::vector<double>, 2> qf, v;
  for (int j = 0; j < 2; ++j) {
    qf[j] = filtfilt(fq, q[j]);
    v[j] = derivative(qf[j], dt);
  }
  Columns ya, yb;
  for (int j = 0; j < 2; ++j) {
    for (int c = 0; c < 6; ++c) {
      ya[j][c].resize(n);
      yb[j][c].resize(n);
    }
  }
  RegressorRows a, b;
  for (std::size_t k = 0; k < n; ++k) {
    regressor_split(Vec2(qf[0][k], qf[1][k]), Vec2(v[0][k], v[1][k]), a, b);
    for (int j = 0; j < 2; ++j) {
      for (int c = 0; c < 6; ++c) {
        ya[j][c][k] = a(j, kJointParameters[j][c]);
        yb[j][c][k] = b(j, kJointParameters[j][c]);
      }
    }
  }
  Columns out;
  for (int j = 0; j < 2; ++j) {
    for (int c = 0; c < 6; ++c) {
      const std::vector<double> dya = derivative(filtfilt(f, ya[j][c]), dt);
      std::vector<double> col = filtfilt(f, yb[j][c]);
      for (std::size_t k = 0; k < n; ++k) col[k] += dya[k];
      out[j][c] = std::move(col);
    }
  }
  if (qf_out) *qf_out = std::move(qf);
  if (v_out) *v_out = std::move(v);
  return out;
}

// The reference in joint space: q_r = h^-1(y_d), unwrapped, each joint shifted by whole turns
// to lie nearest the measured angle at the segment's start. False if y_d leaves the reach.
bool reference_angles(const TickGrid& g, const Kinematics& kin,
                      std::array<std::vector<double>, 2>& qr) {
  const std::size_t n = g.q[0].size();
  for (auto& x : qr) x.resize(n);
  Vec2 prev = g.q_first;
  for (std::size_t k = 0; k < n; ++k) {
    Vec2 q;
    if (!kin.inverse(Vec2(g.yd[0][k], g.yd[1][k]), q)) return false;
    for (int j = 0; j < 2; ++j) {
      double x = q(j);
      x += 2.0 * M_PI * std::round((prev(j) - x) / (2.0 * M_PI));
      qr[static_cast<std::size_t>(j)][k] = x;
      prev(j) = x;
    }
  }
  return true;
}

SegmentSignals filter_segment(const Telemetry& run, std::size_t first, std::size_t last,
                              const Biquad& f, const Biquad& fq, double dt, const Kinematics& kin,
                              ExcitationStats& stats, const IdentificationOptions& opt,
                              const Dither* dither) {
  const TickGrid g = tick_grid(run, first, last, dt);
  const std::size_t n = g.q[0].size();
  std::uniform_real_distribution<double> unit(-0.5, 0.5);
  std::array<std::vector<double>, 2> q = g.q, u, qr;
  for (std::size_t j = 0; j < 2; ++j) {
    u[j].resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      if (dither) q[j][k] += dither->quantum_rad[j] * unit(*dither->rng);
      // u_k is held from tick k to k + 1: centred on sample k it is the mean of u_{k-1}, u_k.
      u[j][k] = 0.5 * ((k > 0 ? g.u[j][k - 1] : g.u[j][k]) + g.u[j][k]);
    }
  }
  SegmentSignals s;
  std::array<std::vector<double>, 2> qf, v;
  s.column = filtered_columns(q, f, fq, dt, &qf, &v);
  // Without a reachable reference the measurement is its own instrument (plain least squares).
  s.instrument =
      reference_angles(g, kin, qr) ? filtered_columns(qr, f, fq, dt, nullptr, nullptr) : s.column;
  for (int j = 0; j < 2; ++j) {
    s.fu[j] = filtfilt(f, u[j]);
    const auto [lo, hi] = std::minmax_element(qf[j].begin(), qf[j].end());
    stats.range_deg[j] = std::max(stats.range_deg[j], (*hi - *lo) * 180.0 / M_PI);
    stats.reversals[j] += reversals(v[j], opt.reversal_speed_rad_s);
    s.slow[j] = near_slow(v[j], opt.min_speed_rad_s,
                          static_cast<std::size_t>(std::lround(opt.slow_window_s / dt)));
    for (const double x : v[j]) {
      stats.max_speed_rad_s[j] = std::max(stats.max_speed_rad_s[j], std::abs(x));
    }
  }
  s.qf = std::move(qf);
  return s;
}

// Which rows of a segment are kept: every step-th, margin from each end.
struct RowPick {
  std::size_t margin = 0, step = 1;
  const Biquad* filter = nullptr;  // the parallel filter F (for the residual columns)
  double dt = 0.0;
  int harmonics = 0;
};

void append_rows(const SegmentSignals& s, const RowPick& pick, int segment, IdentificationData& d) {
  const std::size_t n = s.fu[0].size();
  for (int j = 0; j < 2; ++j) {
    std::vector<std::size_t> keep, slow;
    for (std::size_t k = pick.margin; k + pick.margin < n; k += pick.step) {
      (s.slow[j][k] ? slow : keep).push_back(k);
    }
    if (pick.harmonics > 0) {
      append_residual_columns({s.qf[j], s.fu[j], s.column[j], keep, slow}, *pick.filter, pick.dt,
                              pick.harmonics, d.residual_columns[j]);
    }
    JointEquations& e = d.joint[j];
    const Eigen::Index old = e.phi.rows();
    const auto added = static_cast<Eigen::Index>(keep.size());
    e.phi.conservativeResize(old + added, 6);
    e.instrument.conservativeResize(old + added, 6);
    e.fu.conservativeResize(old + added);
    for (Eigen::Index r = 0; r < added; ++r) {
      const std::size_t k = keep[static_cast<std::size_t>(r)];
      for (int c = 0; c < 6; ++c) {
        e.phi(old + r, c) = s.column[j][c][k];
        e.instrument(old + r, c) = s.instrument[j][c][k];
      }
      e.fu(old + r) = s.fu[j][k];
      e.segment.push_back(segment);
    }
  }
}

// ---- the samples' bounds (dataset.h) ---------------------------------------------------------

// The file's line of row i: as the reader saw it, else as if one row per line after the header.
std::size_t line_of(const Telemetry& run, std::size_t i) {
  return run.row_lines.size() == run.rows.size() ? run.row_lines[i] : i + 2;
}

IdentifyError bad_sample(const Telemetry& run, std::size_t i, const char* column, double v,
                         const std::string& why) {
  char value[64];
  std::snprintf(value, sizeof value, "%.6g", v);
  return IdentifyError(run.path + ":" + std::to_string(line_of(run, i)) + ": " + column + " = " +
                       value + " " + why + ": not a sample of the rig");
}

void check_bounded(const Telemetry& run, std::size_t i, const char* column, double v, double bound,
                   const char* unit) {
  if (!std::isfinite(v)) throw bad_sample(run, i, column, v, "is not a finite number");
  if (std::abs(v) > bound) {
    char why[96];
    std::snprintf(why, sizeof why, "is beyond +-%g %s", bound, unit);
    throw bad_sample(run, i, column, v, why);
  }
}

// Every driven row, the columns the fit reads: finite and within the bounds of dataset.h.
void refuse_bad_samples(const Telemetry& run, const IdentificationOptions& opt) {
  static constexpr const char* kQ[2] = {"q1", "q2"};
  static constexpr const char* kU[2] = {"u1", "u2"};
  static constexpr const char* kYd[2] = {"yd1", "yd2"};
  constexpr double kWrittenRounding = 1.0 + 1e-6;  // u is written to 6 significant digits
  for (std::size_t i = 0; i < run.rows.size(); ++i) {
    const TickRecord& r = run.rows[i];
    if (!driven(r.state)) continue;
    check_bounded(run, i, "t", r.t_s, kMaxSampleTime_s, "s");
    for (std::size_t j = 0; j < 2; ++j) {
      check_bounded(run, i, kQ[j], r.q[j], kMaxSampleAngle_rad, "rad");
      check_bounded(run, i, kYd[j], r.yd[j], std::numeric_limits<double>::max(), "m");
      if (std::isfinite(r.u[j]) && std::abs(r.u[j]) > opt.u_max_V[j] * kWrittenRounding) {
        char why[160];
        std::snprintf(why, sizeof why,
                      "is beyond +-%g V (the D/A's range, or limits.u_max_V of --config)",
                      opt.u_max_V[j]);
        throw bad_sample(run, i, kU[j], r.u[j], why);
      }
      check_bounded(run, i, kU[j], r.u[j], std::numeric_limits<double>::max(), "V");
    }
    if (i > 0 && r.state == LoopState::kRunning && run.rows[i - 1].state == LoopState::kRunning &&
        r.t_s < run.rows[i - 1].t_s) {
      throw bad_sample(run, i, "t", r.t_s,
                       "goes back from the previous Running row's " +
                           std::to_string(run.rows[i - 1].t_s) + " s");
    }
  }
}

}  // namespace

Pair encoder_quantum(const std::vector<Telemetry>& runs) {
  Pair quantum{0.0, 0.0};
  for (const Telemetry& run : runs) {
    for (std::size_t i = 1; i < run.rows.size(); ++i) {
      for (std::size_t j = 0; j < 2; ++j) {
        const double step = std::abs(run.rows[i].q[j] - run.rows[i - 1].q[j]);
        if (step > 1e-12 && (quantum[j] == 0.0 || step < quantum[j])) quantum[j] = step;
      }
    }
  }
  return quantum;
}

IdentificationData build_equations(const std::vector<Telemetry>& runs,
                                   const IdentificationOptions& opt, const Kinematics& kin,
                                   const Dither* dither) {
  IdentificationData d;
  for (auto& e : d.joint) {
    e.phi.resize(0, 6);
    e.instrument.resize(0, 6);
  }
  int segment = 0;
  for (const Telemetry& run : runs) {
    if (!run.has_joint_angles) {
      throw IdentifyError(run.path +
                          ": no q1, q2 columns: identification needs the measured "
                          "joint angles (telemetry of armctld or armctl simulate)");
    }
    refuse_bad_samples(run, opt);
    const double dt = period_of(run, d.notes);
    if (!(dt >= 1e-5 && dt <= 0.1)) {  // loop.period_s's range
      char why[160];
      std::snprintf(why, sizeof why,
                    ": the trajectory clock t gives a period of %g s between Running rows, no "
                    "loop's (1e-5..0.1 s)",
                    dt);
      throw IdentifyError(run.path + why);
    }
    if (d.period_s > 0.0 && std::abs(dt - d.period_s) > 1e-9) {
      throw IdentifyError(run.path + ": sampled at a period of " + std::to_string(dt) +
                          " s, the other runs at " + std::to_string(d.period_s) + " s");
    }
    d.period_s = dt;
    const Biquad f = butterworth_lowpass(opt.cutoff_hz, 1.0 / dt);
    const Biquad fq = butterworth_lowpass(opt.velocity_cutoff_hz, 1.0 / dt);
    const auto margin = static_cast<std::size_t>(std::ceil(opt.edge_margin_s / dt));
    const auto step = std::max<std::size_t>(
        1, static_cast<std::size_t>(std::lround(1.0 / (opt.row_rate_hz * dt))));
    std::size_t filled = 0, breaks = 0;
    for (const auto& [first, last] : driven_stretches(run, dt, filled, breaks)) {
      const double length_s = static_cast<double>(sample_period(run, run.rows[last - 1], dt) -
                                                  sample_period(run, run.rows[first], dt) + 1) *
                              dt;
      if (length_s < opt.min_segment_s) continue;
      const SegmentSignals s =
          filter_segment(run, first, last, f, fq, dt, kin, d.stats, opt, dither);
      append_rows(s, RowPick{margin, step, &f, dt, opt.ripple_harmonics}, segment++, d);
      d.stats.used_s += length_s - 2.0 * static_cast<double>(margin) * dt;
      ++d.stats.segments;
    }
    if (filled > 0) {
      d.notes.push_back(run.path + ": " + std::to_string(filled) +
                        " missing tick(s) filled (q interpolated, u held as the D/A held it)");
    }
    if (breaks > 0) {
      d.notes.push_back(run.path + ": " + std::to_string(breaks) + " gap(s) of more than " +
                        std::to_string(kMaxFilledTicks) +
                        " ticks (telemetry.decimation above 1, or dropped rows) cut the run");
    }
  }
  if (d.stats.segments == 0) {
    char why[256];
    std::snprintf(why, sizeof why,
                  "the runs hold no driven stretch of every tick at least %g s long (the arm must "
                  "be driven: Running, Approaching, Stopping or Holding; telemetry.decimation: 1)",
                  opt.min_segment_s);
    throw IdentifyError(why);
  }
  return d;
}

}  // namespace armctl
