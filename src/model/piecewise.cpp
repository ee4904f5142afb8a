#include "model/piecewise.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "model/trajectory.h"

namespace armctl {

PiecewisePoly::PiecewisePoly(std::vector<PolySegment> segments, const Vec2& rest_end, int end_row)
    : segments_(std::move(segments)),
      rest_start_(rest_end),
      rest_end_(rest_end),
      end_row_(end_row) {
  start_row_ = end_row;
  if (!segments_.empty()) {
    rest_start_ = segments_.front().c[0];
    start_row_ = segments_.front().file_row;
    end_s_ = segments_.back().t1_s;
  }
}

const PolySegment& PiecewisePoly::segment_at(double t_s) const noexcept {
  // The last segment starting at or before t; t >= 0 = the first t0, so there is one.
  const auto after = std::upper_bound(segments_.begin(), segments_.end(), t_s,
                                      [](double t, const PolySegment& s) { return t < s.t0_s; });
  return *(after - 1);
}

CartesianReference PiecewisePoly::at(double t_s) const noexcept {
  CartesianReference r;
  if (!(t_s >= 0.0)) {  // before the start, or NaN: the start, at rest
    r.y = rest_start_;
    return r;
  }
  if (t_s >= end_s()) {
    r.y = rest_end_;
    return r;
  }
  const PolySegment& s = segment_at(t_s);
  const double u = t_s - s.t0_s;  // [s]
  const auto& c = s.c;
  // Horner's scheme for y, ydot = sum n c_n u^(n-1), yddot = sum n (n-1) c_n u^(n-2).
  r.y = ((((c[5] * u + c[4]) * u + c[3]) * u + c[2]) * u + c[1]) * u + c[0];
  r.ydot = (((5.0 * c[5] * u + 4.0 * c[4]) * u + 3.0 * c[3]) * u + 2.0 * c[2]) * u + c[1];
  r.yddot = ((20.0 * c[5] * u + 12.0 * c[4]) * u + 6.0 * c[3]) * u + 2.0 * c[2];
  return r;
}

int PiecewisePoly::row_at(double t_s) const noexcept {
  if (!(t_s >= 0.0)) return start_row_;
  if (t_s >= end_s()) return end_row_;
  return segment_at(t_s).file_row;
}

double minimum_jerk_duration_s(double distance_m, double max_speed_mps,
                               double max_accel_mps2) noexcept {
  // Peaks of s(tau): s' = 30 tau^2 (1 - tau)^2 is 15/8 at tau = 1/2; s'' = 60 tau (1 - tau)
  // (1 - 2 tau) is 10/sqrt(3) at tau = (3 - sqrt 3)/6. Speed D s'/T, acceleration D s''/T^2.
  const double by_speed_s = 15.0 / 8.0 * distance_m / max_speed_mps;
  const double by_accel_s = std::sqrt(10.0 / std::sqrt(3.0) * distance_m / max_accel_mps2);
  return std::max(by_speed_s, by_accel_s);
}

namespace {

PolySegment rest_segment(double t0_s, double duration_s, const Vec2& p) {
  PolySegment s;
  s.t0_s = t0_s;
  s.t1_s = t0_s + duration_s;
  s.c[0] = p;
  return s;
}

// p0 + (p1 - p0) s(u/T) expanded in u: the coefficients 10/T^3, -15/T^4, 6/T^5 of s.
PolySegment minimum_jerk_segment(double t0_s, double duration_s, const Vec2& p0, const Vec2& p1) {
  const Vec2 d = p1 - p0;
  const double T = duration_s;
  PolySegment s;
  s.t0_s = t0_s;
  s.t1_s = t0_s + T;
  s.c[0] = p0;
  s.c[3] = 10.0 / (T * T * T) * d;
  s.c[4] = -15.0 / (T * T * T * T) * d;
  s.c[5] = 6.0 / (T * T * T * T * T) * d;
  return s;
}

void require_increasing(const std::vector<double>& t_s, std::size_t min_knots, const char* what) {
  if (t_s.size() < min_knots) {
    throw std::invalid_argument(std::string(what) + ": " + std::to_string(t_s.size()) +
                                " knots, at least " + std::to_string(min_knots) + " needed");
  }
  for (std::size_t i = 1; i < t_s.size(); ++i) {
    if (!(t_s[i] > t_s[i - 1])) {
      throw std::invalid_argument(std::string(what) + ": knot " + std::to_string(i + 1) +
                                  " is not after knot " + std::to_string(i) +
                                  " (times must increase)");
    }
  }
}

// A tridiagonal system sub_i x_i-1 + diag_i x_i + sup_i x_i+1 = rhs_i (Thomas' algorithm;
// the spline systems are strictly diagonally dominant, so no pivoting is needed).
struct Tridiagonal {
  std::vector<double> sub, diag, sup;
  std::vector<Vec2> rhs;
  explicit Tridiagonal(std::size_t n) : sub(n, 0.0), diag(n, 0.0), sup(n, 0.0), rhs(n) {}
  std::vector<Vec2> solve() {
    const std::size_t n = diag.size();
    for (std::size_t i = 1; i < n; ++i) {
      const double m = sub[i] / diag[i - 1];
      diag[i] -= m * sup[i - 1];
      rhs[i] -= m * rhs[i - 1];
    }
    std::vector<Vec2> x(n);
    x[n - 1] = rhs[n - 1] / diag[n - 1];
    for (std::size_t i = n - 1; i-- > 0;) x[i] = (rhs[i] - sup[i] * x[i + 1]) / diag[i];
    return x;
  }
};

// The second derivatives M_i at the knots, for zero slope at both ends:
//   2 h0 M0 + h0 M1 = 6 d0,   h_i-1 M_i-1 + 2 (h_i-1 + h_i) M_i + h_i M_i+1 = 6 (d_i - d_i-1),
//   h_n-2 M_n-2 + 2 h_n-2 M_n-1 = -6 d_n-2,   with h_i the steps and d_i the chord slopes.
std::vector<Vec2> clamped_second_derivatives(const std::vector<double>& h,
                                             const std::vector<Vec2>& d) {
  const std::size_t n = h.size() + 1;
  Tridiagonal sys(n);
  sys.diag[0] = 2.0 * h[0];
  sys.sup[0] = h[0];
  sys.rhs[0] = 6.0 * d[0];
  for (std::size_t i = 1; i + 1 < n; ++i) {
    sys.sub[i] = h[i - 1];
    sys.diag[i] = 2.0 * (h[i - 1] + h[i]);
    sys.sup[i] = h[i];
    sys.rhs[i] = 6.0 * (d[i] - d[i - 1]);
  }
  sys.sub[n - 1] = h[n - 2];
  sys.diag[n - 1] = 2.0 * h[n - 2];
  sys.rhs[n - 1] = -6.0 * d[n - 2];
  return sys.solve();
}

// Not-a-knot: M1 - M0 over h0 equals M2 - M1 over h1 (one cubic on the first two intervals), so
// M0 = ((h0 + h1) M1 - h0 M2) / h1, and likewise at the end. Substituted into the first and last
// interior rows this leaves a tridiagonal system in M1 .. M_n-2 (still diagonally dominant:
// (h0 + h1)(h0 + 2 h1) > |h1^2 - h0^2|).
std::vector<Vec2> not_a_knot_second_derivatives(const std::vector<double>& h,
                                                const std::vector<Vec2>& d) {
  const std::size_t n = h.size() + 1, m = n - 2;
  Tridiagonal sys(m);
  for (std::size_t k = 0; k < m; ++k) {
    const std::size_t i = k + 1;  // the knot of row k
    sys.sub[k] = h[i - 1];
    sys.diag[k] = 2.0 * (h[i - 1] + h[i]);
    sys.sup[k] = h[i];
    sys.rhs[k] = 6.0 * (d[i] - d[i - 1]);
  }
  const double h0 = h[0], h1 = h[1], a = h[n - 3], b = h[n - 2];
  sys.diag[0] += h0 * (h0 + h1) / h1;  // (h0 + h1)(h0 + 2 h1) / h1 in all
  sys.sup[0] -= h0 * h0 / h1;          // (h1^2 - h0^2) / h1
  sys.diag[m - 1] += b * (a + b) / a;  // (a + b)(2 a + b) / a
  sys.sub[m - 1] -= b * b / a;         // (a^2 - b^2) / a
  const std::vector<Vec2> inner = sys.solve();
  std::vector<Vec2> M(n);
  std::copy(inner.begin(), inner.end(), M.begin() + 1);
  M[0] = ((h0 + h1) * M[1] - h0 * M[2]) / h1;
  M[n - 1] = ((a + b) * M[n - 2] - b * M[n - 3]) / a;
  return M;
}

}  // namespace

std::vector<PolySegment> minimum_jerk_segments(const std::vector<Vec2>& points,
                                               double max_speed_mps, double max_accel_mps2,
                                               double dwell_s) {
  std::vector<PolySegment> out;
  double t_s = 0.0;
  for (std::size_t i = 0; i + 1 < points.size(); ++i) {
    if (dwell_s > 0.0) {
      out.push_back(rest_segment(t_s, dwell_s, points[i]));
      t_s = out.back().t1_s;
    }
    const double distance_m = (points[i + 1] - points[i]).norm();
    if (distance_m > 0.0) {
      const double T = minimum_jerk_duration_s(distance_m, max_speed_mps, max_accel_mps2);
      out.push_back(minimum_jerk_segment(t_s, T, points[i], points[i + 1]));
      t_s = out.back().t1_s;
    }
  }
  return out;
}

std::vector<PolySegment> cubic_spline_segments(const std::vector<double>& t_s,
                                               const std::vector<Vec2>& y, SplineEnds ends) {
  const bool clamped = ends == SplineEnds::kClampedAtRest;
  require_increasing(t_s, clamped ? 2 : 4, clamped ? "clamped spline" : "not-a-knot spline");
  const std::size_t n = t_s.size();
  std::vector<double> h(n - 1);
  std::vector<Vec2> d(n - 1);  // chord slopes [m/s]
  for (std::size_t i = 0; i + 1 < n; ++i) {
    h[i] = t_s[i + 1] - t_s[i];
    d[i] = (y[i + 1] - y[i]) / h[i];
  }
  const std::vector<Vec2> M =
      clamped ? clamped_second_derivatives(h, d) : not_a_knot_second_derivatives(h, d);
  std::vector<PolySegment> out(n - 1);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    PolySegment& s = out[i];
    s.t0_s = t_s[i];
    s.t1_s = t_s[i + 1];
    s.c[0] = y[i];
    s.c[1] = d[i] - h[i] * (2.0 * M[i] + M[i + 1]) / 6.0;
    s.c[2] = 0.5 * M[i];
    s.c[3] = (M[i + 1] - M[i]) / (6.0 * h[i]);
  }
  return out;
}

std::vector<PolySegment> quintic_hermite_segments(const std::vector<double>& t_s,
                                                  const std::vector<Vec2>& y,
                                                  const std::vector<Vec2>& ydot,
                                                  const std::vector<Vec2>& yddot) {
  require_increasing(t_s, 2, "quintic Hermite");
  std::vector<PolySegment> out(t_s.size() - 1);
  for (std::size_t i = 0; i + 1 < t_s.size(); ++i) {
    const double h = t_s[i + 1] - t_s[i];
    const Vec2 dp = y[i + 1] - y[i];
    const Vec2 &v0 = ydot[i], &v1 = ydot[i + 1], &a0 = yddot[i], &a1 = yddot[i + 1];
    PolySegment& s = out[i];
    s.t0_s = t_s[i];
    s.t1_s = t_s[i + 1];
    // c0..c2 from the start; c3..c5 solve y, ydot, yddot at u = h (the standard quintic basis).
    s.c[0] = y[i];
    s.c[1] = v0;
    s.c[2] = 0.5 * a0;
    s.c[3] = (20.0 * dp - (8.0 * v1 + 12.0 * v0) * h - (3.0 * a0 - a1) * h * h) / (2.0 * h * h * h);
    s.c[4] = (-30.0 * dp + (14.0 * v1 + 16.0 * v0) * h + (3.0 * a0 - 2.0 * a1) * h * h) /
             (2.0 * h * h * h * h);
    s.c[5] = (12.0 * dp - 6.0 * (v1 + v0) * h + (a1 - a0) * h * h) / (2.0 * h * h * h * h * h);
  }
  return out;
}

}  // namespace armctl
