#include "tuning/evaluation.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <exception>
#include <mutex>
#include <thread>

#include "runtime/control_core.h"
#include "runtime/metrics.h"

namespace armctl {

namespace {
constexpr double kSaturationTol_V = 1e-9;
}  // namespace

std::string plant_label(double scale) {
  if (scale == 1.0) return "nominal plant";
  char buf[48];
  std::snprintf(buf, sizeof buf, "plant theta x %g", scale);
  return buf;
}

Evaluation evaluate_offline(const Config& cfg, const SimulationOptions& opt) {
  // run_offline() itself, watching every tick: the whole-run peak |u| and the saturated ticks
  // (max_abs_u_V only counts after the settle time).
  Evaluation ev;
  ev.sim = run_offline(cfg, opt, [&](const TickRecord& rec) {
    for (std::size_t j = 0; j < 2; ++j) {
      const double u = std::abs(rec.u[j]);
      if (u > ev.peak_abs_u_V[j]) {
        ev.peak_abs_u_V[j] = u;
        ev.peak_t_s[j] = static_cast<double>(rec.tick) * cfg.loop.period_s;
      }
      if (u >= cfg.limits.u_max_V(static_cast<int>(j)) - kSaturationTol_V) ++ev.saturated_ticks[j];
    }
  });
  return ev;
}

std::vector<double> plant_scales(double mismatch) {
  if (mismatch > 0.0) return {1.0, 1.0 - mismatch, 1.0 + mismatch};
  return {1.0};
}

std::vector<PlantVariant> scaled_plants(const ThetaVector& theta, double mismatch) {
  std::vector<PlantVariant> plants;
  for (const double scale : plant_scales(mismatch)) {
    PlantVariant v{plant_label(scale), theta};
    for (double& th : v.theta) th *= scale;
    plants.push_back(std::move(v));
  }
  return plants;
}

namespace {

constexpr std::size_t kInertiaTerms = 6;  // theta_1..6 of M-bar (44); theta_7..12 are friction

// theta + k (inertia_sign sigma on theta_1..6, friction_sign sigma on theta_7..12), each
// parameter at least kPlantThetaFloor; the label gets "(theta_9, theta_11 clamped at 1e-06)".
PlantVariant sigma_corner(const std::string& label, const ThetaVector& theta,
                          const ThetaVector& sigma, double k, int inertia_sign, int friction_sign) {
  PlantVariant v{label, theta};
  std::string clamped;
  for (std::size_t i = 0; i < v.theta.size(); ++i) {
    const int sign = i < kInertiaTerms ? inertia_sign : friction_sign;
    v.theta[i] = theta[i] + sign * k * sigma[i];
    if (!(v.theta[i] >= kPlantThetaFloor)) {
      v.theta[i] = kPlantThetaFloor;
      clamped += (clamped.empty() ? "" : ", ") + std::string("theta_") + std::to_string(i + 1);
    }
  }
  if (!clamped.empty()) {
    char floor[32];
    std::snprintf(floor, sizeof floor, "%g", kPlantThetaFloor);
    v.label += " (" + clamped + " clamped at " + floor + ")";
  }
  return v;
}

}  // namespace

std::vector<PlantVariant> identified_plants(const ThetaVector& theta, const ThetaVector& sigma,
                                            double k) {
  char ks[32];
  std::snprintf(ks, sizeof ks, "%g", k);
  const std::string up = std::string(" + ") + ks + " sigma",
                    down = std::string(" - ") + ks + " sigma";
  const std::string base = "identified theta";
  return {sigma_corner(base, theta, sigma, 0.0, 0, 0),
          sigma_corner(base + up, theta, sigma, k, 1, 1),
          sigma_corner(base + down, theta, sigma, k, -1, -1),
          sigma_corner(base + up + " inertia," + down + " friction", theta, sigma, k, 1, -1),
          sigma_corner(base + down + " inertia," + up + " friction", theta, sigma, k, -1, 1)};
}

std::vector<PlantVariant> tune_plants(const Config& base, const TuneOptions& opt) {
  if (!opt.plants.empty()) return opt.plants;
  return scaled_plants(base.plant.theta, opt.mismatch);
}

namespace {

// Every (point, plant) unit evaluated on opt.jobs threads, in unit order (point-major); the
// first exception of any unit rethrown once all are done.
std::vector<Evaluation> evaluate_units(
    const Config& base, const GainSpace& space, const std::vector<std::vector<double>>& points,
    const std::vector<PlantVariant>& plants, const TuneOptions& opt,
    const std::function<void(std::size_t, std::size_t)>& progress) {
  const std::size_t units = points.size() * plants.size();
  std::vector<Evaluation> evals(units);
  std::atomic<std::size_t> next{0}, done{0};
  std::mutex mu;
  std::condition_variable cv;
  std::exception_ptr error;
  const auto worker = [&] {
    while (true) {
      const std::size_t u = next.fetch_add(1, std::memory_order_relaxed);
      if (u >= units) return;
      try {
        Config cfg = base;
        apply_gains(space, points[u / plants.size()], cfg.controller);
        cfg.plant.theta = plants[u % plants.size()].theta;
        evals[u] = evaluate_offline(cfg, opt.sim);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(mu);
        if (!error) error = std::current_exception();
      }
      done.fetch_add(1, std::memory_order_release);
      cv.notify_one();
    }
  };
  const unsigned jobs = std::max(1u, std::min<unsigned>(opt.jobs, static_cast<unsigned>(units)));
  std::vector<std::thread> pool;
  pool.reserve(jobs);
  for (unsigned i = 0; i < jobs; ++i) pool.emplace_back(worker);
  {
    std::size_t reported = units + 1;  // nothing reported yet
    std::unique_lock<std::mutex> lock(mu);
    while (true) {
      const std::size_t d = done.load(std::memory_order_acquire);
      if (progress && d != reported) {
        lock.unlock();
        progress(d, units);
        reported = d;
        lock.lock();
      }
      if (d >= units) break;
      cv.wait_for(lock, std::chrono::milliseconds(100));
    }
  }
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  return evals;
}

// "|u1| reaches ... V >= limit ... V at t = ... s (... s at the limit)" for the first joint whose
// peak |u| reached its limit [V] (within kSaturationTol_V), "" if none did.
std::string saturation_text(const Evaluation& e, const Config& base) {
  char buf[256];
  for (int j = 0; j < 2; ++j) {
    const auto ju = static_cast<std::size_t>(j);
    const double lim = base.limits.u_max_V(j);
    if (e.peak_abs_u_V[ju] >= lim - kSaturationTol_V) {
      std::snprintf(buf, sizeof buf,
                    "|u%d| reaches %.3f V >= limit %g V at t = %.3f s (%.3f s at the limit)", j + 1,
                    e.peak_abs_u_V[ju], lim, e.peak_t_s[ju],
                    static_cast<double>(e.saturated_ticks[ju]) * base.loop.period_s);
      return buf;
    }
  }
  return "";
}

// Adds one plant's evaluation to c: rejected if it faults, saturates the D/A or has no Running
// samples after the settle time; else the worst figures so far. s: the plant's index.
void add_plant(Candidate& c, const Evaluation& e, const PlantVariant& plant, std::size_t s,
               const Config& base) {
  c.plants.push_back(e);
  const SimulationResult& r = e.sim;
  c.peak_abs_u_V = std::max({c.peak_abs_u_V, e.peak_abs_u_V[0], e.peak_abs_u_V[1]});
  if (s == 0) c.nominal_pp_m = r.contour_pp_m;
  if (c.rejected) return;
  const std::string saturation = saturation_text(e, base);
  if (r.fault != FaultCode::kNone) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "faults on the %s: %s at t = %.3f s", plant.label.c_str(),
                  to_string(r.fault), r.fault_t_s);
    c.rejected = true, c.reason = buf;
    if (!saturation.empty()) c.reason += "; it also saturates the D/A: " + saturation;
    return;
  }
  if (!saturation.empty()) {
    c.rejected = true;
    c.reason = "saturates the D/A on the " + plant.label + ": " + saturation;
    return;
  }
  if (!std::isfinite(r.contour_pp_m)) {
    c.rejected = true;
    c.reason = "no Running samples after the settle time on the " + plant.label;
    return;
  }
  c.worst_pp_m = std::max(c.worst_pp_m, r.contour_pp_m);
  c.worst_rms_m = std::max(c.worst_rms_m, r.contour_rms_m);
}

}  // namespace

std::vector<Candidate> run_tune(const Config& base, const GainSpace& space,
                                const std::vector<std::vector<double>>& points,
                                const TuneOptions& opt,
                                const std::function<void(std::size_t, std::size_t)>& progress) {
  const std::vector<PlantVariant> plants = tune_plants(base, opt);
  const std::vector<Evaluation> evals = evaluate_units(base, space, points, plants, opt, progress);
  std::vector<Candidate> out(points.size());
  for (std::size_t p = 0; p < points.size(); ++p) {
    Candidate& c = out[p];
    c.index = p;
    c.point = points[p];
    c.worst_pp_m = -std::numeric_limits<double>::infinity();
    c.worst_rms_m = -std::numeric_limits<double>::infinity();
    for (std::size_t s = 0; s < plants.size(); ++s) {
      add_plant(c, evals[p * plants.size() + s], plants[s], s, base);
    }
    if (c.rejected) c.worst_pp_m = c.worst_rms_m = NAN;
  }
  return out;
}

std::vector<std::size_t> rank_candidates(const std::vector<Candidate>& c) {
  std::vector<std::size_t> order(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const Candidate &x = c[a], &y = c[b];
    if (x.rejected != y.rejected) return !x.rejected;
    if (x.rejected) return x.index < y.index;
    if (x.worst_pp_m != y.worst_pp_m) return x.worst_pp_m < y.worst_pp_m;
    return x.index < y.index;
  });
  return order;
}

// ---- fragments and merging -------------------------------------------------------------------

}  // namespace armctl
