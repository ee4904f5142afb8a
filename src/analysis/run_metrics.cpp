#include "analysis/run_metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>

#include "config/schema.h"
#include "runtime/metrics.h"

namespace armctl {

namespace {

constexpr double kSaturationTol_V = 1e-9;

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

std::string infer_controller(const std::vector<TickRecord>& rows) {
  bool sv = false, id = false;
  for (const TickRecord& r : rows) {
    sv = sv || r.xi[0] != 0.0 || r.xi[1] != 0.0 || r.theta[0] != 0.0 || r.theta[1] != 0.0;
    id = id || r.qd[0] != 0.0 || r.qd[1] != 0.0;
  }
  if (sv && !id) return controller_name(ControllerKind::kSyntheticVelocity);
  if (id && !sv) return controller_name(ControllerKind::kInverseDynamics);
  return sv ? "mixed" : "unknown";
}

// T: given, else the median of dt / dtick over consecutive Running rows, else 1 ms; and the
// most common tick increment between rows (the decimation).
void infer_period_and_step(const std::vector<TickRecord>& rows, const RunMetricsOptions& opt,
                           RunMetrics& m) {
  std::vector<double> per_tick;
  std::map<std::uint64_t, std::size_t> steps;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const TickRecord &a = rows[i - 1], &b = rows[i];
    if (b.tick > a.tick) ++steps[b.tick - a.tick];
    if (a.state == LoopState::kRunning && b.state == LoopState::kRunning && b.tick > a.tick &&
        b.t_s > a.t_s) {
      per_tick.push_back((b.t_s - a.t_s) / static_cast<double>(b.tick - a.tick));
    }
  }
  if (opt.period_s > 0.0) {
    m.period_s = opt.period_s;
  } else if (!per_tick.empty()) {
    // Round to the microsecond: t is printed with 6 decimals.
    m.period_s = std::round(median(per_tick) * 1e6) / 1e6;
    m.period_inferred = true;
  } else {
    m.period_s = 1e-3;
  }
  std::size_t best = 0;
  for (const auto& [step, count] : steps) {
    if (count > best) best = count, m.tick_step = step;
  }
}

// The Cartesian errors y_d - y per axis [m] of the Running rows after the settle time.
class CartesianErrors {
 public:
  void add(const TickRecord& r) {
    for (int j = 0; j < 2; ++j) {
      const double e = r.yd[j] - r.y[j];
      min_[j] = std::min(min_[j], e);
      max_[j] = std::max(max_[j], e);
      sq_[j] += e * e;
    }
    ++n_;
  }
  void finish(RunMetrics& m) const {
    for (int j = 0; j < 2; ++j) {
      m.err_max_abs_m[j] = n_ ? std::max(std::abs(min_[j]), std::abs(max_[j])) : NAN;
      m.err_pp_m[j] = n_ ? max_[j] - min_[j] : NAN;
      m.err_rms_m[j] = n_ ? std::sqrt(sq_[j] / static_cast<double>(n_)) : NAN;
    }
  }

 private:
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  Pair min_{kInf, kInf}, max_{-kInf, -kInf}, sq_{};
  std::uint64_t n_ = 0;
};

// One pass over the rows, once T and the tick step are known.
class RowPass {
 public:
  RowPass(const RunMetricsOptions& opt, RunMetrics& m)
      : opt_(opt), m_(m), stats_(opt.settle_s), period_ns_(std::llround(m.period_s * 1e9)) {}

  void add(const TickRecord& r, const TickRecord* previous) {
    stats_.add(r);
    note_fault(r);
    note_running(r);
    note_voltages(r);
    note_timing(r, previous);
  }

  void finish() {
    m_.contour_samples = stats_.samples();
    m_.contour_pp_m = stats_.peak_to_peak_m();
    m_.contour_rms_m = stats_.rms_m();
    m_.contour_true_pp_m = stats_.true_peak_to_peak_m();
    m_.max_abs_u_settled_V = stats_.max_abs_u_V();
    // A file without the etrack column read 0 there: unknown, not zero.
    m_.track_max_m = opt_.tracking_column ? stats_.track_max_m() : NAN;
    m_.track_rms_m = opt_.tracking_column ? stats_.track_rms_m() : NAN;
    if (!std::isnan(t_run_first_)) m_.running_s = t_run_last_ - t_run_first_;
    errors_.finish(m_);
    for (int j = 0; j < 2; ++j) {
      m_.saturated_s[j] = static_cast<double>(m_.saturated_rows[j]) *
                          static_cast<double>(m_.tick_step) * m_.period_s;
    }
    m_.saturated_any_s = static_cast<double>(m_.saturated_rows_any) *
                         static_cast<double>(m_.tick_step) * m_.period_s;
    m_.latency_us = latency_->summary();
    m_.exec_us = exec_->summary();
  }

 private:
  // The first fault row's code, tick and time.
  void note_fault(const TickRecord& r) {
    if (r.state == LoopState::kFault && m_.fault == FaultCode::kNone) {
      m_.fault = r.fault;
      m_.fault_tick = r.tick;
      m_.fault_t_s = r.t_s;
    }
  }

  void note_running(const TickRecord& r) {
    if (r.state != LoopState::kRunning) return;
    ++m_.running_rows;
    if (std::isnan(t_run_first_)) t_run_first_ = r.t_s;
    t_run_last_ = r.t_s;
    if (r.t_s >= opt_.settle_s) errors_.add(r);
  }

  // |u_i| over every row, and the rows at the limit (saturated).
  void note_voltages(const TickRecord& r) {
    bool any = false;
    for (int j = 0; j < 2; ++j) {
      const double u = std::abs(r.u[j]);
      m_.max_abs_u_V[j] = std::max(m_.max_abs_u_V[j], u);
      if (u >= opt_.u_limit_V - kSaturationTol_V) {
        ++m_.saturated_rows[j];
        any = true;
      }
    }
    if (any) ++m_.saturated_rows_any;
  }

  // The timing histograms, overruns and the ticks missing since the previous row.
  void note_timing(const TickRecord& r, const TickRecord* previous) {
    // The daemon's figures are whole nanoseconds, printed to the nanosecond: rounding recovers
    // them exactly (below 16 ms, where a float still resolves 0.5 ns; beyond, >= T anyway).
    const std::int64_t latency_ns = std::llround(static_cast<double>(r.wake_latency_us) * 1e3);
    const std::int64_t exec_ns = std::llround(static_cast<double>(r.exec_us) * 1e3);
    if (m_.has_timing) {
      latency_->record(latency_ns);
      exec_->record(exec_ns);
    }
    const double busy = static_cast<double>(r.wake_latency_us) + static_cast<double>(r.exec_us);
    m_.max_busy_us = std::max(m_.max_busy_us, busy);
    if (previous != nullptr && m_.tick_step == 1 && r.tick > previous->tick + 1) {
      const std::uint64_t missing = r.tick - previous->tick - 1;
      m_.missing_ticks += missing;
      ++m_.gaps;
      (prev_overrun_ ? m_.missing_after_overrun : m_.missing_other) += missing;
    }
    // The daemon's own rule (PeriodicLoop): an overrun is a tick with latency + exec >= T.
    prev_overrun_ = m_.has_timing && latency_ns + exec_ns >= period_ns_;
    if (prev_overrun_) ++m_.overrun_rows;
  }

  const RunMetricsOptions& opt_;
  RunMetrics& m_;
  ContourStats stats_;
  CartesianErrors errors_;
  double t_run_first_ = NAN, t_run_last_ = NAN;
  // On the heap: a histogram of 1 us bins is large.
  std::unique_ptr<TimingHistogram> latency_ = std::make_unique<TimingHistogram>();
  std::unique_ptr<TimingHistogram> exec_ = std::make_unique<TimingHistogram>();
  std::int64_t period_ns_;
  bool prev_overrun_ = false;
};

}  // namespace

RunMetrics compute_run_metrics(const std::vector<TickRecord>& rows, const RunMetricsOptions& opt) {
  RunMetrics m;
  m.rows = rows.size();
  m.controller = infer_controller(rows);
  if (rows.empty()) {
    m.period_s = opt.period_s > 0.0 ? opt.period_s : 1e-3;
    m.contour_pp_m = m.contour_rms_m = m.contour_true_pp_m = m.max_abs_u_settled_V = NAN;
    m.track_max_m = m.track_rms_m = NAN;
    return m;
  }
  m.first_tick = rows.front().tick;
  m.last_tick = rows.back().tick;
  m.final_state = rows.back().state;
  m.has_timing = opt.timing_columns;
  infer_period_and_step(rows, opt, m);
  RowPass pass(opt, m);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    pass.add(rows[i], i > 0 ? &rows[i - 1] : nullptr);
  }
  pass.finish();
  return m;
}

}  // namespace armctl
