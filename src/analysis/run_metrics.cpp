#include "analysis/run_metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>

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
  if (sv && !id) return "synthetic-velocity";
  if (id && !sv) return "inverse-dynamics";
  return sv ? "mixed" : "unknown";
}

}  // namespace

RunMetrics compute_run_metrics(const std::vector<TickRecord>& rows, const RunMetricsOptions& opt) {
  RunMetrics m;
  m.rows = rows.size();
  m.controller = infer_controller(rows);
  if (rows.empty()) {
    m.period_s = opt.period_s > 0.0 ? opt.period_s : 1e-3;
    m.contour_pp_m = m.contour_rms_m = m.contour_true_pp_m = m.max_abs_u_settled_V = NAN;
    return m;
  }
  m.first_tick = rows.front().tick;
  m.last_tick = rows.back().tick;
  m.final_state = rows.back().state;
  m.has_timing = opt.timing_columns;

  // T: given, else the median of dt / dtick over consecutive Running rows, else 1 ms.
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

  ContourStats stats(opt.settle_s);
  constexpr double kInf = std::numeric_limits<double>::infinity();
  Pair err_min{kInf, kInf}, err_max{-kInf, -kInf}, err_sq{};
  std::uint64_t err_n = 0;
  double t_run_first = NAN, t_run_last = NAN;
  auto latency = std::make_unique<TimingHistogram>();
  auto exec = std::make_unique<TimingHistogram>();
  const std::int64_t period_ns = std::llround(m.period_s * 1e9);
  bool prev_overrun = false;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const TickRecord& r = rows[i];
    stats.add(r);
    if (r.state == LoopState::kFault && m.fault == FaultCode::kNone) {
      m.fault = r.fault;
      m.fault_tick = r.tick;
      m.fault_t_s = r.t_s;
    }
    if (r.state == LoopState::kRunning) {
      ++m.running_rows;
      if (std::isnan(t_run_first)) t_run_first = r.t_s;
      t_run_last = r.t_s;
      if (r.t_s >= opt.settle_s) {
        for (int j = 0; j < 2; ++j) {
          const double e = r.yd[j] - r.y[j];
          err_min[j] = std::min(err_min[j], e);
          err_max[j] = std::max(err_max[j], e);
          err_sq[j] += e * e;
        }
        ++err_n;
      }
    }
    bool any = false;
    for (int j = 0; j < 2; ++j) {
      const double u = std::abs(r.u[j]);
      m.max_abs_u_V[j] = std::max(m.max_abs_u_V[j], u);
      if (u >= opt.u_limit_V - kSaturationTol_V) {
        ++m.saturated_rows[j];
        any = true;
      }
    }
    if (any) ++m.saturated_rows_any;
    // The daemon's figures are whole nanoseconds, printed to the nanosecond: rounding recovers
    // them exactly (below 16 ms, where a float still resolves 0.5 ns; beyond, >= T anyway).
    const std::int64_t latency_ns = std::llround(static_cast<double>(r.wake_latency_us) * 1e3);
    const std::int64_t exec_ns = std::llround(static_cast<double>(r.exec_us) * 1e3);
    if (m.has_timing) {
      latency->record(latency_ns);
      exec->record(exec_ns);
    }
    const double busy = static_cast<double>(r.wake_latency_us) + static_cast<double>(r.exec_us);
    m.max_busy_us = std::max(m.max_busy_us, busy);
    if (i > 0 && m.tick_step == 1 && r.tick > rows[i - 1].tick + 1) {
      const std::uint64_t missing = r.tick - rows[i - 1].tick - 1;
      m.missing_ticks += missing;
      ++m.gaps;
      (prev_overrun ? m.missing_after_overrun : m.missing_other) += missing;
    }
    // The daemon's own rule (PeriodicLoop): an overrun is a tick with latency + exec >= T.
    prev_overrun = m.has_timing && latency_ns + exec_ns >= period_ns;
    if (prev_overrun) ++m.overrun_rows;
  }
  m.contour_samples = stats.samples();
  m.contour_pp_m = stats.peak_to_peak_m();
  m.contour_rms_m = stats.rms_m();
  m.contour_true_pp_m = stats.true_peak_to_peak_m();
  m.max_abs_u_settled_V = stats.max_abs_u_V();
  if (!std::isnan(t_run_first)) m.running_s = t_run_last - t_run_first;
  for (int j = 0; j < 2; ++j) {
    m.err_max_abs_m[j] = err_n ? std::max(std::abs(err_min[j]), std::abs(err_max[j])) : NAN;
    m.err_pp_m[j] = err_n ? err_max[j] - err_min[j] : NAN;
    m.err_rms_m[j] = err_n ? std::sqrt(err_sq[j] / static_cast<double>(err_n)) : NAN;
    m.saturated_s[j] =
        static_cast<double>(m.saturated_rows[j]) * static_cast<double>(m.tick_step) * m.period_s;
  }
  m.saturated_any_s =
      static_cast<double>(m.saturated_rows_any) * static_cast<double>(m.tick_step) * m.period_s;
  m.latency_us = latency->summary();
  m.exec_us = exec->summary();
  return m;
}

}  // namespace armctl
