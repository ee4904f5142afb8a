#include "model/polyline.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace armctl {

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
    Block b;
    b.first_segment = first;
    b.end_segment = std::min(first + kBlockSegments, segments);
    // The block's points are those of its segments: first .. end_segment (cyclically).
    Vec2 lo = points_[first], hi = points_[first];
    for (int i = first; i <= b.end_segment; ++i) {
      lo = lo.cwiseMin(points_[i % n]);
      hi = hi.cwiseMax(points_[i % n]);
    }
    b.centre = 0.5 * (lo + hi);
    for (int i = first; i <= b.end_segment; ++i) {
      b.radius_m = std::max(b.radius_m, (points_[i % n] - b.centre).norm());
    }
    // Rounding in the radius must not let the bound skip a block holding the closest point.
    b.radius_m = b.radius_m * (1.0 + 1e-12) + 1e-15;
    blocks_.push_back(b);
  }
}

int Polyline::segment_count() const noexcept {
  const int n = static_cast<int>(points_.size());
  if (n < 2) return 0;
  return closed_ ? n : n - 1;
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

double Polyline::block_distance2(const Vec2& y, const Block& b, double best2) const noexcept {
  for (int i = b.first_segment; i < b.end_segment; ++i) best2 = min_distance2(y, i, best2);
  return best2;
}

double Polyline::distance(const Vec2& y) const noexcept {
  if (points_.empty()) return std::numeric_limits<double>::infinity();
  if (blocks_.empty()) return (y - points_.front()).norm();
  // The block whose centre is nearest first: its distance is a good bound for the others.
  std::size_t nearest = 0;
  double nearest2 = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < blocks_.size(); ++k) {
    const double c2 = (y - blocks_[k].centre).squaredNorm();
    if (c2 < nearest2) {
      nearest2 = c2;
      nearest = k;
    }
  }
  double best2 = block_distance2(y, blocks_[nearest], std::numeric_limits<double>::infinity());
  double best = std::sqrt(best2);
  for (std::size_t k = 0; k < blocks_.size(); ++k) {
    const Block& b = blocks_[k];
    // Skip unless |y - c| < R + best: every point of the block is at least |y - c| - R away.
    const double reach = b.radius_m + best;
    if (k == nearest || (y - b.centre).squaredNorm() >= reach * reach) continue;
    const double d2 = block_distance2(y, b, best2);
    if (d2 < best2) {
      best2 = d2;
      best = std::sqrt(best2);
    }
  }
  return best;
}

}  // namespace armctl
