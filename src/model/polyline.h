// A path's geometry as a polyline, and the distance from a point to it: the contouring error of
// every trajectory kind but the circle, computed every tick of the 1 kHz loop.
//
// The segments are grouped into blocks of kBlockSegments consecutive segments and the blocks
// into groups of kGroupBlocks, each block and group with a bounding circle (centre c, radius R)
// that holds its points and so, by convexity, its segments. A block or group whose lower bound
// |y - c| - R is not below the best distance so far cannot hold the closest point and is
// skipped unopened. The block with the nearest centre in the group with the nearest centre is
// searched first, so that the bound prunes from the start: a query near the path costs about
// one pass over the groups and a few groups' blocks and blocks' segments instead of every
// segment, and a path that passes the same place many times (laps in a file) stays cheap.
#pragma once

#include <vector>

#include "model/kinematics.h"

namespace armctl {

class Polyline {
 public:
  static constexpr int kBlockSegments = 8;
  static constexpr int kGroupBlocks = 16;

  Polyline() = default;
  // closed: a segment also joins the last point to the first (one period of a periodic path).
  // Allocates (off the loop); an empty points gives distance() = +inf.
  Polyline(std::vector<Vec2> points, bool closed);

  [[nodiscard]] const std::vector<Vec2>& points() const noexcept { return points_; }
  [[nodiscard]] bool closed() const noexcept { return closed_; }
  // The Euclidean distance [m] from y to the closest point of the polyline; noexcept, no
  // allocation, O(number of points) at worst.
  [[nodiscard]] double distance(const Vec2& y) const noexcept;

 private:
  // A bounding circle of the items [first, end): segments for a block, blocks for a group.
  struct Bound {
    Vec2 centre = Vec2::Zero();  // [m]
    double radius_m = 0.0;       // covers every point of its segments [m]
    int first = 0;
    int end = 0;
  };
  [[nodiscard]] int segment_count() const noexcept;
  // The bounding circle of segments [first, end) (their points first .. end, cyclically).
  [[nodiscard]] Bound bound_of_segments(int first, int end) const;
  // The squared distance [m^2] from y to segment i (points i and i + 1, cyclically), or best2
  // if that is smaller: the running minimum.
  [[nodiscard]] double min_distance2(const Vec2& y, int i, double best2) const noexcept;
  [[nodiscard]] double block_distance2(const Vec2& y, const Bound& b, double best2) const noexcept;
  // The index of the bound in [first, end) whose centre is nearest to y.
  [[nodiscard]] static int nearest(const std::vector<Bound>& bounds, int first, int end,
                                   const Vec2& y) noexcept;

  std::vector<Vec2> points_;
  bool closed_ = false;
  std::vector<double> inverse_length2_;  // 1 / |p_{i+1} - p_i|^2 [1/m^2], 0 for a zero segment
  std::vector<Bound> blocks_;
  std::vector<Bound> groups_;
};

}  // namespace armctl
