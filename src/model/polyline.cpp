#include "model/polyline.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace armctl {

namespace {

// Whether a bounding circle (c, R) may hold a point closer to y than best [m]: every point of it
// is at least |y - c| - R from y.
bool may_hold(const Vec2& centre, double radius_m, const Vec2& y, double best) noexcept {
  const double reach = radius_m + best;
  return (y - centre).squaredNorm() < reach * reach;
}

}  // namespace

Polyline::Polyline(std::vector<Vec2> points, bool closed)
    : points_(std::move(points)), closed_(closed) {
  const int segments = segment_count();
  const int n = static_cast<int>(points_.size());
  inverse_length2_.resize(static_cast<std::size_t>(segments));
  for (int i = 0; i < segments; ++i) {
    const double len2 = (points_[(i + 1) % n] - points_[i]).squaredNorm();
    inverse_length2_[i] = len2 > 0.0 ? 1.0 / len2 : 0.0;
  }
  for (int first = 0; first < segments; first += kBlockSegments) {
    blocks_.push_back(bound_of_segments(first, std::min(first + kBlockSegments, segments)));
  }
  const int blocks = static_cast<int>(blocks_.size());
  for (int first = 0; first < blocks; first += kGroupBlocks) {
    const int end = std::min(first + kGroupBlocks, blocks);
    Bound g = bound_of_segments(blocks_[first].first, blocks_[end - 1].end);
    g.first = first;
    g.end = end;
    groups_.push_back(g);
  }
}

int Polyline::segment_count() const noexcept {
  const int n = static_cast<int>(points_.size());
  if (n < 2) return 0;
  return closed_ ? n : n - 1;
}

Polyline::Bound Polyline::bound_of_segments(int first, int end) const {
  const int n = static_cast<int>(points_.size());
  Bound b;
  b.first = first;
  b.end = end;
  Vec2 lo = points_[first], hi = points_[first];
  for (int i = first; i <= end; ++i) {
    lo = lo.cwiseMin(points_[i % n]);
    hi = hi.cwiseMax(points_[i % n]);
  }
  b.centre = 0.5 * (lo + hi);
  for (int i = first; i <= end; ++i) {
    b.radius_m = std::max(b.radius_m, (points_[i % n] - b.centre).norm());
  }
  // Rounding in the radius must not let the bound skip the closest point.
  b.radius_m = b.radius_m * (1.0 + 1e-12) + 1e-15;
  return b;
}

double Polyline::min_distance2(const Vec2& y, int i, double best2) const noexcept {
  const int j = i + 1 == static_cast<int>(points_.size()) ? 0 : i + 1;
  const Vec2& a = points_[i];
  const Vec2 d = points_[j] - a;
  const Vec2 w = y - a;
  // The foot of the perpendicular at a + s d, s clamped to the segment [0, 1].
  const double s = std::clamp(w.dot(d) * inverse_length2_[i], 0.0, 1.0);
  return std::min(best2, (w - s * d).squaredNorm());
}

double Polyline::block_distance2(const Vec2& y, const Bound& b, double best2) const noexcept {
  for (int i = b.first; i < b.end; ++i) best2 = min_distance2(y, i, best2);
  return best2;
}

int Polyline::nearest(const std::vector<Bound>& bounds, int first, int end,
                      const Vec2& y) noexcept {
  int best = first;
  double best2 = std::numeric_limits<double>::infinity();
  for (int k = first; k < end; ++k) {
    const double c2 = (y - bounds[k].centre).squaredNorm();
    if (c2 < best2) {
      best2 = c2;
      best = k;
    }
  }
  return best;
}

double Polyline::distance(const Vec2& y) const noexcept {
  if (points_.empty()) return std::numeric_limits<double>::infinity();
  if (blocks_.empty()) return (y - points_.front()).norm();
  // A first bound from the nearest block of the nearest group, to prune the rest with.
  const Bound& seed_group = groups_[nearest(groups_, 0, static_cast<int>(groups_.size()), y)];
  const int seed = nearest(blocks_, seed_group.first, seed_group.end, y);
  double best2 = block_distance2(y, blocks_[seed], std::numeric_limits<double>::infinity());
  double best = std::sqrt(best2);
  for (const Bound& g : groups_) {
    if (!may_hold(g.centre, g.radius_m, y, best)) continue;
    for (int k = g.first; k < g.end; ++k) {
      const Bound& b = blocks_[k];
      if (k == seed || !may_hold(b.centre, b.radius_m, y, best)) continue;
      const double d2 = block_distance2(y, b, best2);
      if (d2 < best2) {
        best2 = d2;
        best = std::sqrt(best2);
      }
    }
  }
  return best;
}

}  // namespace armctl
