#pragma once
//! The one uniform-grid index over the segments of a polyline in the YZ plane, used by the
//! metrics (closest points, Hausdorff, normal-line crossings) and by the simulated world
//! (sim/contour.hpp: closest point, the segments near the tool disc).
//!
//! Each segment is registered in every grid cell it passes through (a supercover, not its
//! bounding box), cells stored in CSR form with the segment's geometry inline (no indirection
//! in the query loops). Queries are const, noexcept, never allocate and are thread-safe.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "psdtrace/types.hpp"

namespace psdtrace {

//! The point of a polyline closest to a query point.
struct ClosestPoint {
  double distance = std::numeric_limits<double>::infinity();  //!< [m]
  double y = 0.0;                                              //!< closest point, y [m]
  double z = 0.0;                                              //!< closest point, z [m]
  Eigen::Index segment = -1;  //!< segment index i (points i -> i+1)
  double t = 0.0;             //!< position on that segment, 0 at point i, 1 at point i+1
};

//! A polyline with a uniform-grid index of its segments: closest-point and normal-line
//! queries in about constant time per query (10^5 queries against 10^4 segments in
//! milliseconds). The points are copied; queries are const and thread-safe. Zero-length
//! segments are allowed (a point).
class PolylineIndex {
 public:
  //! Throws InvalidArgument naming `field` unless `polyline` has >= 2 finite points.
  explicit PolylineIndex(const Eigen::Ref<const RowMatrixX2d>& polyline, const char* field = "polyline");

  //! Closest point of the polyline to (y, z) (distance NaN, segment -1 for a non-finite query).
  //! Of equally close segments the lowest index.
  ClosestPoint closest(double y, double z) const noexcept;

  //! As closest(), but gives up (false, `out` untouched) when no point of the polyline is
  //! within max_distance of (y, z): cheap for a point far from the polyline.
  bool closest_within(double y, double z, double max_distance, ClosestPoint& out) const noexcept;

  //! Calls visit(segment) once for every segment that passes through a cell the square
  //! [y - reach, y + reach] x [z - reach, z + reach] overlaps: a superset of the segments
  //! within `reach` of (y, z), in cell order. Nothing for a non-finite query or reach < 0.
  template <typename Visit>
  void for_each_segment_near(double y, double z, double reach, Visit&& visit) const noexcept;

  //! The segments of for_each_segment_near in ascending order, written to `out`; returns how
  //! many, or capacity + 1 when there are more than `capacity` (then `out` holds no usable list).
  std::size_t segments_near(double y, double z, double reach, std::int32_t* out,
                            std::size_t capacity) const noexcept;

  //! The crossing of the half-line (y, z) + lambda (dir_y, dir_z), 0 <= lambda <= max_distance,
  //! with the polyline that has the smallest lambda; returns lambda [m], or +inf when there is
  //! none (also for non-finite arguments). (dir_y, dir_z) must be a unit vector. Segments
  //! parallel to the line are ignored.
  double first_crossing(double y, double z, double dir_y, double dir_z,
                        double max_distance) const noexcept;

  //! Arc length along the polyline [m] of a closest point returned by closest().
  double arc_length_at(const ClosestPoint& point) const noexcept;

  const RowMatrixX2d& points() const noexcept { return points_; }
  //! Cumulative arc length at each point [m].
  const Eigen::VectorXd& cumulative_length() const noexcept { return cumulative_; }
  double length() const noexcept { return cumulative_[cumulative_.size() - 1]; }
  Eigen::Index segment_count() const noexcept { return points_.rows() - 1; }
  double cell_size() const noexcept { return cell_; }

 private:
  // A segment as listed in a cell: start, edge vector (end - start), |edge|^2, index.
  struct Entry {
    double ay, az, ey, ez, length_squared;
    std::int32_t segment;
  };
  static void test_entry(const Entry& entry, double y, double z, ClosestPoint& best, double& best_squared) noexcept;
  // The ring search of closest(): false when nothing lies within sqrt(max_squared).
  bool search(double y, double z, double max_squared, ClosestPoint& best, double& best_squared) const noexcept;

  RowMatrixX2d points_;
  Eigen::VectorXd cumulative_;
  double origin_y_ = 0.0, origin_z_ = 0.0, cell_ = 1.0;
  long long cells_y_ = 1, cells_z_ = 1;
  std::vector<std::int32_t> cell_start_;  // CSR: entries of cell c in [start[c], start[c+1])
  std::vector<Entry> cell_entries_;
  // Per entry: the columns its segment occupies in the entry's row and in the row below (empty,
  // first > last, in the segment's lowest row). A segment's columns move monotonically from row
  // to row, so a box query meets it first in the row where the row below does not reach into
  // the box's columns, at its first column inside the box: for_each_segment_near reports it there.
  struct CellSpan {
    std::int32_t first, last, previous_first, previous_last;
  };
  std::vector<CellSpan> cell_spans_;
  static long long cell_index(double offset, double cell) noexcept {
    const double value = std::floor(offset / cell);
    return static_cast<long long>(value < -1.0e15 ? -1.0e15 : (value > 1.0e15 ? 1.0e15 : value));
  }
};

template <typename Visit>
void PolylineIndex::for_each_segment_near(double y, double z, double reach, Visit&& visit) const noexcept {
  if (!(std::isfinite(y) && std::isfinite(z) && reach >= 0.0)) return;
  const long long lowest = 0;
  const long long col_first = std::max(lowest, cell_index(y - reach - origin_y_, cell_));
  const long long col_last = std::min(cells_y_ - 1, cell_index(y + reach - origin_y_, cell_));
  const long long row_first = std::max(lowest, cell_index(z - reach - origin_z_, cell_));
  const long long row_last = std::min(cells_z_ - 1, cell_index(z + reach - origin_z_, cell_));
  for (long long row = row_first; row <= row_last; ++row) {
    for (long long col = col_first; col <= col_last; ++col) {
      const std::size_t cell = static_cast<std::size_t>(row * cells_y_ + col);
      for (std::int32_t k = cell_start_[cell]; k < cell_start_[cell + 1]; ++k) {
        const CellSpan& span = cell_spans_[static_cast<std::size_t>(k)];
        if (col != std::max<long long>(span.first, col_first)) continue;  // met earlier in this row
        if (row > row_first && span.previous_first <= span.previous_last && span.previous_first <= col_last &&
            span.previous_last >= col_first) {
          continue;  // met in the row below
        }
        visit(cell_entries_[static_cast<std::size_t>(k)].segment);
      }
    }
  }
}

}  // namespace psdtrace
