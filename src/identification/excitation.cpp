#include "identification/excitation.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>

#include "identification/regressor.h"
#include "identification/theta_fragment.h"
#include "model/dynamics.h"

namespace armctl {

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kPenaltyWeight = 1e3;
constexpr double kMaxLogCondition = 20.0;  // the cost of a regressor with a zero column

// The design variables: offsets (2), then per joint the sine and the cosine coefficients of
// harmonics 1..N [rad].
struct Series {
  double w = 0.0;  // base angular frequency [rad/s]
  int n = 0;
  const double* x = nullptr;
  [[nodiscard]] double offset(int j) const { return x[j]; }
  [[nodiscard]] double sin_coef(int j, int k) const { return x[2 + j * 2 * n + k]; }
  [[nodiscard]] double cos_coef(int j, int k) const { return x[2 + j * 2 * n + n + k]; }
  void at(double t, Vec2& q, Vec2& qd, Vec2& qdd) const {
    for (int j = 0; j < 2; ++j) {
      q(j) = offset(j);
      qd(j) = 0.0;
      qdd(j) = 0.0;
      for (int k = 0; k < n; ++k) {
        const double kw = (k + 1) * w, s = std::sin(kw * t), c = std::cos(kw * t);
        const double a = sin_coef(j, k), b = cos_coef(j, k);
        q(j) += a * s + b * c;
        qd(j) += kw * (a * c - b * s);
        qdd(j) -= kw * kw * (a * s + b * c);
      }
    }
  }
};

// The series starting (and, over whole periods, ending) at rest at `start`: per joint, the
// first harmonic's sine coefficient is -sum_k k a_k over the others (qdot(0) = 0), its cosine
// coefficient -sum_k k^2 b_k (qddot(0) = 0), and the offset start - sum_k b_k (q(0) = start).
// The run then begins where the arm rests, with no approach to plan, and ends there.
std::vector<double> at_rest(std::vector<double> x, int n, const Vec2& start) {
  for (int j = 0; j < 2; ++j) {
    const std::size_t first = 2 + static_cast<std::size_t>(j) * 2 * static_cast<std::size_t>(n);
    const auto sin_at = [&](int k) -> double& { return x[first + static_cast<std::size_t>(k)]; };
    const auto cos_at = [&](int k) -> double& {
      return x[first + static_cast<std::size_t>(n) + static_cast<std::size_t>(k)];
    };
    double sa = 0.0, sb = 0.0;
    for (int k = 1; k < n; ++k) {
      sa += (k + 1) * sin_at(k);
      sb += (k + 1) * (k + 1) * cos_at(k);
    }
    sin_at(0) = -sa;
    cos_at(0) = -sb;
    double sum_cos = 0.0;
    for (int k = 0; k < n; ++k) sum_cos += cos_at(k);
    x[static_cast<std::size_t>(j)] = start(j) - sum_cos;
  }
  return x;
}

struct Evaluation {
  double log_condition = kMaxLogCondition;
  double penalty = 0.0;
  double max_speed = 0.0, max_accel = 0.0, max_voltage = 0.0;
  [[nodiscard]] double cost() const { return log_condition + kPenaltyWeight * penalty; }
};

class DesignProblem {
 public:
  DesignProblem(const Config& c, const ExcitationOptions& o, double base_period_s)
      : c_(c), o_(o), kin_(c.model), model_(c.model.theta), w_(2.0 * M_PI / base_period_s) {
    const int samples = std::max(200, 40 * o.harmonics);
    for (int i = 0; i < samples; ++i) t_.push_back(base_period_s * i / samples);
    window_ = static_cast<std::size_t>(std::ceil(o.slow_window_s * samples / base_period_s));
    vmax_ = std::min(o.max_speed_rad_s, c.limits.max_joint_speed_rad_s);
    amax_ = std::min(o.max_accel_rad_s2, c.limits.max_joint_accel_rad_s2);
    start_ = (o.start_deg ? *o.start_deg : c.plant.q0_deg) * kDeg;
  }

  [[nodiscard]] int dimension() const { return 2 + 4 * o_.harmonics; }
  [[nodiscard]] const Vec2& start() const { return start_; }

  // x's first-harmonic coefficients are replaced (at_rest) unless `free_start`.
  [[nodiscard]] Evaluation evaluate(const std::vector<double>& x_in,
                                    bool free_start = false) const {
    const std::vector<double> x = free_start ? x_in : at_rest(x_in, o_.harmonics, start_);
    const Series s{w_, o_.harmonics, x.data()};
    Evaluation e;
    std::array<Eigen::Matrix<double, 6, 6>, 2> gram{};
    for (int j = 0; j < 2; ++j) {
      gram[j].setZero();
    }
    std::array<double, 8> worst{};  // the largest scaled violation of each constraint
    const std::size_t m = t_.size();
    std::vector<RegressorRows> rows(m);
    std::array<std::vector<double>, 2> speed{std::vector<double>(m), std::vector<double>(m)};
    for (std::size_t i = 0; i < m; ++i) {
      Vec2 q, qd, qdd;
      s.at(t_[i], q, qd, qdd);
      rows[i] = regressor(q, qd, qdd);
      const Vec2 u =
          rows[i] * Eigen::Map<const Eigen::Matrix<double, 12, 1>>(model_.theta().data());
      constraints(q, qd, qdd, u, worst, e);
      for (int j = 0; j < 2; ++j) speed[j][i] = std::abs(qd(j));
    }
    for (std::size_t i = 0; i < m; ++i) {
      for (int j = 0; j < 2; ++j) {
        // The fit leaves out a joint's rows within slow_window_s of a speed below min_speed
        // (the series is periodic: the window wraps); a weight rising to 1 keeps the cost
        // continuous (the column normalisation makes it blind to the weights' overall scale).
        double slowest = speed[j][i];
        for (std::size_t d = 1; d <= window_; ++d) {
          slowest = std::min({slowest, speed[j][(i + d) % m], speed[j][(i + m - d % m) % m]});
        }
        const double r = slowest / o_.min_speed_rad_s;
        const double weight = r >= 1.0 ? 1.0 : r * r * r * r;
        Eigen::Matrix<double, 6, 1> row;
        for (int c = 0; c < 6; ++c) row(c) = rows[i](j, kJointParameters[j][c]);
        gram[j] += weight * row * row.transpose();
      }
    }
    for (const double v : worst) e.penalty += v * v;
    e.log_condition = std::max(log_condition(gram[0]), log_condition(gram[1]));
    return e;
  }

 private:
  // cond of the column-normalised regressor from its Gram matrix: sqrt(lambda_max/lambda_min)
  // of D^-1 G D^-1, D = sqrt(diag G).
  static double log_condition(const Eigen::Matrix<double, 6, 6>& g) {
    const Eigen::Matrix<double, 6, 1> d = g.diagonal().cwiseSqrt();
    if (!(d.minCoeff() > 1e-12)) return kMaxLogCondition;
    const Eigen::Matrix<double, 6, 6> n =
        d.cwiseInverse().asDiagonal() * g * d.cwiseInverse().asDiagonal();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> es(n, Eigen::EigenvaluesOnly);
    const double lo = es.eigenvalues()(0), hi = es.eigenvalues()(5);
    if (!(lo > 0.0)) return kMaxLogCondition;
    return std::min(kMaxLogCondition, 0.5 * std::log10(hi / lo));
  }

  void constraints(const Vec2& q, const Vec2& qd, const Vec2& qdd, const Vec2& u,
                   std::array<double, 8>& worst, Evaluation& e) const {
    const LimitsConfig& l = c_.limits;
    const auto over = [&](std::size_t i, double excess) { worst[i] = std::max(worst[i], excess); };
    for (int j = 0; j < 2; ++j) {
      const double lo = (l.q_min_deg(j) + o_.joint_margin_deg) * kDeg;
      const double hi = (l.q_max_deg(j) - o_.joint_margin_deg) * kDeg;
      over(0, (q(j) - hi) / 0.1);
      over(0, (lo - q(j)) / 0.1);
      over(3, (std::abs(qd(j)) - vmax_) / vmax_);
      over(4, (std::abs(qdd(j)) - amax_) / amax_);
      over(5, (std::abs(u(j)) - o_.voltage_share * l.u_max_V(j)) / l.u_max_V(j));
      e.max_speed = std::max(e.max_speed, std::abs(qd(j)));
      e.max_accel = std::max(e.max_accel, std::abs(qdd(j)));
      e.max_voltage = std::max(e.max_voltage, std::abs(u(j)));
    }
    // The reference is tracked in operational space and mapped back by (50), whose joint 1
    // angle jumps by a turn where the tip's polar angle crosses +-pi: stay clear of that cut.
    const Vec2 tip = kin_.forward(q);
    const double polar =
        q(0) - M_PI / 2.0 +
        std::atan2(kin_.l2() * std::sin(q(1)), kin_.l1() + kin_.l2() * std::cos(q(1)));
    over(6, (std::abs(polar) - (M_PI - o_.joint_margin_deg * kDeg)) / 0.1);
    const double r = tip.norm();
    over(1, (r - (l.workspace_r_max_m - o_.workspace_margin_m)) / 0.01);
    over(1, ((l.workspace_r_min_m + o_.workspace_margin_m) - r) / 0.01);
    over(2, (o_.det_j_factor * l.det_j_min_m2 - std::abs(kin_.jacobian_det(q))) / l.det_j_min_m2);
  }

  const Config& c_;
  const ExcitationOptions& o_;
  Kinematics kin_;
  Dynamics model_;
  double w_;
  double vmax_, amax_;
  Vec2 start_;
  std::size_t window_ = 0;  // slow_window_s in samples
  std::vector<double> t_;
};

// Nelder-Mead (reflection 1, expansion 2, contraction 0.5, shrink 0.5) from x0 with initial
// steps `step`, at most max_evals evaluations.
std::vector<double> nelder_mead(const std::function<double(const std::vector<double>&)>& f,
                                const std::vector<double>& x0, const std::vector<double>& step,
                                int max_evals) {
  const std::size_t n = x0.size();
  std::vector<std::vector<double>> p(n + 1, x0);
  std::vector<double> fv(n + 1);
  for (std::size_t i = 0; i < n; ++i) p[i + 1][i] += step[i];
  int evals = 0;
  for (std::size_t i = 0; i <= n; ++i, ++evals) fv[i] = f(p[i]);
  std::vector<std::size_t> idx(n + 1);
  while (evals < max_evals) {
    for (std::size_t i = 0; i <= n; ++i) idx[i] = i;
    std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return fv[a] < fv[b]; });
    const std::size_t best = idx[0], worst = idx[n], second = idx[n - 1];
    if (fv[worst] - fv[best] < 1e-10) break;
    std::vector<double> centroid(n, 0.0);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t d = 0; d < n; ++d) centroid[d] += p[idx[i]][d] / static_cast<double>(n);
    const auto along = [&](double a) {
      std::vector<double> x(n);
      for (std::size_t d = 0; d < n; ++d) x[d] = centroid[d] + a * (p[worst][d] - centroid[d]);
      return x;
    };
    std::vector<double> xr = along(-1.0);
    const double fr = f(xr);
    ++evals;
    if (fr < fv[best]) {
      std::vector<double> xe = along(-2.0);
      const double fe = f(xe);
      ++evals;
      if (fe < fr) {
        p[worst] = xe, fv[worst] = fe;
      } else {
        p[worst] = xr, fv[worst] = fr;
      }
    } else if (fr < fv[second]) {
      p[worst] = xr, fv[worst] = fr;
    } else {
      std::vector<double> xc = along(fr < fv[worst] ? -0.5 : 0.5);
      const double fc = f(xc);
      ++evals;
      if (fc < std::min(fr, fv[worst])) {
        p[worst] = xc, fv[worst] = fc;
      } else {
        for (std::size_t i = 1; i <= n; ++i) {
          for (std::size_t d = 0; d < n; ++d)
            p[idx[i]][d] = p[best][d] + 0.5 * (p[idx[i]][d] - p[best][d]);
          fv[idx[i]] = f(p[idx[i]]);
          ++evals;
        }
      }
    }
  }
  return p[static_cast<std::size_t>(std::min_element(fv.begin(), fv.end()) - fv.begin())];
}

// The start: the offsets at the reference posture (inside the joint limits), the coefficients
// small and random, smaller for higher harmonics.
std::vector<double> random_start(const Config& c, const ExcitationOptions& o,
                                 std::mt19937_64& rng) {
  std::vector<double> x(2 + 4 * static_cast<std::size_t>(o.harmonics), 0.0);
  for (int j = 0; j < 2; ++j) {
    const double lo = c.limits.q_min_deg(j) + o.joint_margin_deg;
    const double hi = c.limits.q_max_deg(j) - o.joint_margin_deg;
    x[static_cast<std::size_t>(j)] = std::clamp(c.plant.q0_deg(j), lo, hi) * kDeg;
  }
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  for (std::size_t i = 2; i < x.size(); ++i) {
    const int k = static_cast<int>((i - 2) % static_cast<std::size_t>(o.harmonics)) + 1;
    x[i] = u(rng) / k;
  }
  return x;
}

JointFourierParams to_params(const std::vector<double>& x, int n, double base_hz) {
  JointFourierParams p;
  p.base_hz = base_hz;
  p.offset_rad = Vec2(x[0], x[1]);
  for (std::size_t j = 0; j < 2; ++j) {
    p.sin_rad[j].assign(x.begin() + static_cast<std::ptrdiff_t>(2 + j * 2 * n),
                        x.begin() + static_cast<std::ptrdiff_t>(2 + j * 2 * n + n));
    p.cos_rad[j].assign(x.begin() + static_cast<std::ptrdiff_t>(2 + j * 2 * n + n),
                        x.begin() + static_cast<std::ptrdiff_t>(2 + (j + 1) * 2 * n));
  }
  return p;
}

// The plain sinusoid's cost: q1 = offset_1 + A sin(w t), q2 = offset_2 + A cos(w t), with A
// the largest (by bisection) that keeps every constraint.
double sinusoid_log_condition(const DesignProblem& prob, const std::vector<double>& design, int n) {
  std::vector<double> x(design.size(), 0.0);
  const std::vector<double> effective = at_rest(design, n, prob.start());
  x[0] = effective[0];
  x[1] = effective[1];
  const auto set = [&](double a) {
    x[2] = a;                                    // joint 1, sin, harmonic 1
    x[2 + 3 * static_cast<std::size_t>(n)] = a;  // joint 2, cos, harmonic 1
  };
  double lo = 0.0, hi = M_PI;
  for (int i = 0; i < 40; ++i) {
    const double mid = 0.5 * (lo + hi);
    set(mid);
    (prob.evaluate(x, true).penalty > 0.0 ? hi : lo) = mid;
  }
  set(lo);
  return prob.evaluate(x, true).log_condition;
}

// The condition number is blind to the excitation's size, the encoders' resolution is not: the
// design's coefficients scaled by the largest factor (bisection, up to 10) that keeps every
// constraint. Scaling keeps the start at rest (at_rest is linear in them).
std::vector<double> scaled_to_limits(const DesignProblem& prob, const std::vector<double>& x) {
  const auto scaled = [&](double s) {
    std::vector<double> y = x;
    for (std::size_t i = 2; i < y.size(); ++i) y[i] *= s;
    return y;
  };
  if (prob.evaluate(x).penalty > 0.0) return x;
  double lo = 1.0, hi = 10.0;
  for (int i = 0; i < 40; ++i) {
    const double mid = 0.5 * (lo + hi);
    (prob.evaluate(scaled(mid)).penalty > 0.0 ? hi : lo) = mid;
  }
  return scaled(lo);
}

std::string trajectory_text(const JointFourierParams& p, double duration_s) {
  std::string s = "trajectory:\n  kind: joint_fourier\n  joint_fourier:\n";
  char line[160];
  std::snprintf(line, sizeof line, "    base_hz: %.9g\n    offset_deg: [%.6f, %.6f]\n", p.base_hz,
                p.offset_rad(0) / kDeg, p.offset_rad(1) / kDeg);
  s += line;
  for (const auto& [key, coef] :
       {std::pair{"sin_deg", &p.sin_rad}, std::pair{"cos_deg", &p.cos_rad}}) {
    s += std::string("    ") + key + ": [";
    for (std::size_t j = 0; j < 2; ++j) {
      s += j == 0 ? "[" : ", [";
      for (std::size_t k = 0; k < (*coef)[j].size(); ++k) {
        std::snprintf(line, sizeof line, "%s%.6f", k == 0 ? "" : ", ", (*coef)[j][k] / kDeg);
        s += line;
      }
      s += "]";
    }
    s += "]\n";
  }
  std::snprintf(line, sizeof line, "  duration_s: %.9g\n", duration_s);
  return s + line;
}

// nullopt if the configuration accepts the trajectory (config/feasibility.h), else its first
// error.
std::optional<std::string> feasibility_refusal(const Config& c, const std::string& text) {
  const TrajectoryOverride t{"excitation", text};
  const ConfigResult r = parse_config(c.text, c.source_path, {}, &t);
  if (r.config) return std::nullopt;
  return r.errors.empty() ? std::string("refused") : r.errors.front();
}

}  // namespace

ExcitationDesign design_excitation(const Config& c, const ExcitationOptions& o) {
  if (!(o.duration_s > 0.0) || !(o.period_s > 0.0) || o.period_s > o.duration_s ||
      o.harmonics < 1) {
    throw IdentifyError("the design needs a duration, a base period within it and a harmonic");
  }
  const double periods = std::max(1.0, std::round(o.duration_s / o.period_s));
  const double base_period_s = o.duration_s / periods;  // whole periods in the run
  const DesignProblem prob(c, o, base_period_s);
  std::mt19937_64 rng(o.seed);
  std::vector<double> best;
  Evaluation best_eval;
  for (int start = 0; start < o.starts; ++start) {
    std::vector<double> x = random_start(c, o, rng);
    std::vector<double> step(x.size(), 0.05);
    step[0] = step[1] = 0.2;
    x = nelder_mead([&](const std::vector<double>& v) { return prob.evaluate(v).cost(); }, x, step,
                    o.evaluations);
    const Evaluation e = prob.evaluate(x);
    if (best.empty() || e.cost() < best_eval.cost()) best = x, best_eval = e;
  }
  best = scaled_to_limits(prob, best);
  best_eval = prob.evaluate(best);
  ExcitationDesign d;
  d.duration_s = o.duration_s;
  // The sampled design may still graze a limit between its samples: scale until it passes.
  for (;; ++d.scaled_down) {
    d.fourier =
        to_params(at_rest(best, o.harmonics, prob.start()), o.harmonics, 1.0 / base_period_s);
    const std::optional<std::string> refusal =
        feasibility_refusal(c, trajectory_text(d.fourier, d.duration_s));
    if (!refusal && best_eval.penalty == 0.0) break;
    if (d.scaled_down == 20)
      throw IdentifyError("no feasible excitation was found: " +
                          refusal.value_or("the design breaks the design limits (speed, "
                                           "acceleration, voltage or a margin)"));
    for (std::size_t i = 2; i < best.size(); ++i) best[i] *= 0.9;
    best_eval = prob.evaluate(best);
  }
  d.condition_number = std::pow(10.0, best_eval.log_condition);
  d.sinusoid_condition_number = std::pow(10.0, sinusoid_log_condition(prob, best, o.harmonics));
  d.max_speed_rad_s = best_eval.max_speed;
  d.max_accel_rad_s2 = best_eval.max_accel;
  d.max_model_voltage_V = best_eval.max_voltage;
  return d;
}

double excitation_condition(const Config& c, const JointFourierParams& p,
                            const ExcitationOptions& o) {
  ExcitationOptions own = o;
  own.harmonics =
      static_cast<int>(std::max({p.sin_rad[0].size(), p.sin_rad[1].size(), p.cos_rad[0].size(),
                                 p.cos_rad[1].size(), std::size_t{1}}));
  const int n = own.harmonics;
  std::vector<double> x(2 + 4 * static_cast<std::size_t>(n), 0.0);
  x[0] = p.offset_rad(0);
  x[1] = p.offset_rad(1);
  for (std::size_t j = 0; j < 2; ++j) {
    for (std::size_t k = 0; k < p.sin_rad[j].size(); ++k) x[2 + j * 2 * n + k] = p.sin_rad[j][k];
    for (std::size_t k = 0; k < p.cos_rad[j].size(); ++k)
      x[2 + j * 2 * n + n + k] = p.cos_rad[j][k];
  }
  const DesignProblem prob(c, own, 1.0 / p.base_hz);
  return std::pow(10.0, prob.evaluate(x, true).log_condition);
}

std::string excitation_yaml(const ExcitationDesign& d, const std::string& comment) {
  std::string s;
  std::size_t from = 0;
  while (from <= comment.size() && !comment.empty()) {
    const std::size_t nl = comment.find('\n', from);
    s +=
        "# " + comment.substr(from, nl == std::string::npos ? std::string::npos : nl - from) + "\n";
    if (nl == std::string::npos) break;
    from = nl + 1;
  }
  return s + trajectory_text(d.fourier, d.duration_s);
}

}  // namespace armctl
