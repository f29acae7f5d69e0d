// Uniform grid over the segments of a polyline (psdtrace/polyline_index.hpp): each segment is
// registered in every cell it passes through (a supercover, not its bounding box), cells stored
// in CSR form with the segment's geometry inline. The metrics and the simulated world's Contour
// both query it.
#include "psdtrace/polyline_index.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "metrics/detail/polyline_check.hpp"

namespace psdtrace {

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

long long floor_to_cell(double offset, double cell) noexcept {
  const double value = std::clamp(std::floor(offset / cell), -1.0e15, 1.0e15);
  return static_cast<long long>(value);
}

}  // namespace

PolylineIndex::PolylineIndex(const Eigen::Ref<const RowMatrixX2d>& polyline, const char* field) {
  detail::check_polyline_points(field, polyline);
  if (polyline.rows() > std::numeric_limits<std::int32_t>::max()) {
    throw InvalidArgument(std::string(field) + " has too many points for the index");
  }
  points_ = polyline;
  const Eigen::Index count = points_.rows();
  const Eigen::Index segments = count - 1;
  cumulative_.resize(count);
  cumulative_[0] = 0.0;
  for (Eigen::Index i = 1; i < count; ++i) {
    cumulative_[i] = cumulative_[i - 1] + std::hypot(points_(i, 0) - points_(i - 1, 0),
                                                     points_(i, 1) - points_(i - 1, 1));
  }
  const double min_y = points_.col(0).minCoeff(), max_y = points_.col(0).maxCoeff();
  const double min_z = points_.col(1).minCoeff(), max_z = points_.col(1).maxCoeff();
  const double extent_y = max_y - min_y, extent_z = max_z - min_z;
  const double mean_length = cumulative_[count - 1] / static_cast<double>(segments);
  // About one segment per cell along the curve, at most ~4 cells per segment in all.
  cell_ = std::max({mean_length, std::sqrt(extent_y * extent_z / (2.0 * static_cast<double>(segments))),
                    std::max(extent_y, extent_z) / 4096.0});
  if (!(cell_ > 0.0) || !std::isfinite(cell_)) cell_ = 1.0;
  origin_y_ = min_y;
  origin_z_ = min_z;
  cells_y_ = floor_to_cell(extent_y, cell_) + 1;
  cells_z_ = floor_to_cell(extent_z, cell_) + 1;

  const double margin = 1.0e-9 * cell_;
  // Calls visit(cell, span) for every cell the segment passes through (with a small margin),
  // row by row upwards; span = the segment's columns in this row and in the row below.
  auto for_each_cell = [&](Eigen::Index segment, auto&& visit) {
    CellSpan span{0, -1, 0, -1};
    const double ay = points_(segment, 0), az = points_(segment, 1);
    const double by = points_(segment + 1, 0), bz = points_(segment + 1, 1);
    const double dz = bz - az;
    const long long row_first =
        std::max(0LL, floor_to_cell(std::min(az, bz) - margin - origin_z_, cell_));
    const long long row_last =
        std::min(cells_z_ - 1, floor_to_cell(std::max(az, bz) + margin - origin_z_, cell_));
    for (long long row = row_first; row <= row_last; ++row) {
      double y_low = std::min(ay, by), y_high = std::max(ay, by);
      if (std::abs(dz) > 0.0) {
        const double z_low = origin_z_ + static_cast<double>(row) * cell_ - margin;
        const double z_high = z_low + cell_ + 2.0 * margin;
        const double t0 = std::clamp((z_low - az) / dz, 0.0, 1.0);
        const double t1 = std::clamp((z_high - az) / dz, 0.0, 1.0);
        const double y0 = ay + t0 * (by - ay), y1 = ay + t1 * (by - ay);
        y_low = std::min(y0, y1);
        y_high = std::max(y0, y1);
      }
      const long long col_first = std::max(0LL, floor_to_cell(y_low - margin - origin_y_, cell_));
      const long long col_last =
          std::min(cells_y_ - 1, floor_to_cell(y_high + margin - origin_y_, cell_));
      span.previous_first = span.first;
      span.previous_last = span.last;
      span.first = static_cast<std::int32_t>(col_first);
      span.last = static_cast<std::int32_t>(col_last);
      for (long long col = col_first; col <= col_last; ++col) visit(row * cells_y_ + col, span);
    }
  };

  const std::size_t cell_count = static_cast<std::size_t>(cells_y_ * cells_z_);
  cell_start_.assign(cell_count + 1, 0);
  for (Eigen::Index segment = 0; segment < segments; ++segment) {
    for_each_cell(segment, [&](long long cell, const CellSpan&) { ++cell_start_[static_cast<std::size_t>(cell) + 1]; });
  }
  for (std::size_t c = 0; c < cell_count; ++c) cell_start_[c + 1] += cell_start_[c];
  cell_entries_.resize(static_cast<std::size_t>(cell_start_[cell_count]));
  cell_spans_.resize(cell_entries_.size());
  std::vector<std::int32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (Eigen::Index segment = 0; segment < segments; ++segment) {
    const double ay = points_(segment, 0), az = points_(segment, 1);
    const double ey = points_(segment + 1, 0) - ay, ez = points_(segment + 1, 1) - az;
    const Entry entry{ay, az, ey, ez, ey * ey + ez * ez, static_cast<std::int32_t>(segment)};
    for_each_cell(segment, [&](long long cell, const CellSpan& span) {
      const std::size_t k = static_cast<std::size_t>(fill[static_cast<std::size_t>(cell)]++);
      cell_entries_[k] = entry;
      cell_spans_[k] = span;
    });
  }
}

void PolylineIndex::test_entry(const Entry& entry, double y, double z, ClosestPoint& best,
                               double& best_squared) noexcept {
  const double ay = entry.ay, az = entry.az, ey = entry.ey, ez = entry.ez;
  double t = 0.0;
  if (entry.length_squared > 0.0) t = std::clamp(((y - ay) * ey + (z - az) * ez) / entry.length_squared, 0.0, 1.0);
  const double cy = ay + t * ey, cz = az + t * ez;
  const double squared = (y - cy) * (y - cy) + (z - cz) * (z - cz);
  if (squared < best_squared || (squared == best_squared && entry.segment < best.segment)) {
    best_squared = squared;
    best.y = cy;
    best.z = cz;
    best.segment = entry.segment;
    best.t = t;
  }
}

bool PolylineIndex::search(double y, double z, double max_squared, ClosestPoint& best,
                           double& best_squared) const noexcept {
  best_squared = max_squared;
  const long long cx = floor_to_cell(y - origin_y_, cell_);
  const long long cz = floor_to_cell(z - origin_z_, cell_);
  const long long outside_y = cx < 0 ? -cx : (cx >= cells_y_ ? cx - cells_y_ + 1 : 0);
  const long long outside_z = cz < 0 ? -cz : (cz >= cells_z_ ? cz - cells_z_ + 1 : 0);
  auto visit = [&](long long col, long long row) {
    const std::size_t cell = static_cast<std::size_t>(row * cells_y_ + col);
    for (std::int32_t k = cell_start_[cell]; k < cell_start_[cell + 1]; ++k) {
      test_entry(cell_entries_[static_cast<std::size_t>(k)], y, z, best, best_squared);
    }
  };
  for (long long ring = std::max(outside_y, outside_z);; ++ring) {
    // Every cell of this ring is at least (ring - 1) cells from the query: nothing closer than
    // max_squared can lie in it or beyond.
    if (ring > 0 && !(best.segment >= 0)) {
      const double gap = static_cast<double>(ring - 1) * cell_;
      if (gap * gap > max_squared) break;
    }
    const long long row_low = cz - ring, row_high = cz + ring;
    const long long col_low = std::max(0LL, cx - ring), col_high = std::min(cells_y_ - 1, cx + ring);
    for (long long row : {row_low, row_high}) {  // top and bottom rows of the ring
      if (row < 0 || row >= cells_z_) continue;
      for (long long col = col_low; col <= col_high; ++col) visit(col, row);
      if (ring == 0) break;
    }
    if (ring > 0) {
      const long long inner_low = std::max(0LL, row_low + 1), inner_high = std::min(cells_z_ - 1, row_high - 1);
      for (long long col : {cx - ring, cx + ring}) {  // left and right columns
        if (col < 0 || col >= cells_y_) continue;
        for (long long row = inner_low; row <= inner_high; ++row) visit(col, row);
      }
    }
    // Every segment not seen yet lies in cells of a ring > `ring`: at least ring * cell away.
    if (best_squared < kInfinity) {
      const double reach = static_cast<double>(ring) * cell_;
      if (best_squared <= reach * reach) break;
    }
    if (cx - ring <= 0 && cx + ring >= cells_y_ - 1 && cz - ring <= 0 && cz + ring >= cells_z_ - 1) break;
  }
  return best.segment >= 0;
}

ClosestPoint PolylineIndex::closest(double y, double z) const noexcept {
  ClosestPoint best;
  if (!(std::isfinite(y) && std::isfinite(z))) {
    best.distance = std::numeric_limits<double>::quiet_NaN();
    return best;
  }
  double best_squared = kInfinity;
  search(y, z, kInfinity, best, best_squared);
  best.distance = std::sqrt(best_squared);
  return best;
}

bool PolylineIndex::closest_within(double y, double z, double max_distance, ClosestPoint& out) const noexcept {
  if (!(std::isfinite(y) && std::isfinite(z) && max_distance >= 0.0)) return false;
  ClosestPoint best;
  double best_squared = kInfinity;
  // Slightly above max_distance^2 so a point exactly at max_distance counts.
  if (!search(y, z, max_distance * max_distance * (1.0 + 1e-12) + 1e-300, best, best_squared)) return false;
  best.distance = std::sqrt(best_squared);
  out = best;
  return true;
}

std::size_t PolylineIndex::segments_near(double y, double z, double reach, std::int32_t* out,
                                         std::size_t capacity) const noexcept {
  std::size_t count = 0;
  for_each_segment_near(y, z, reach, [&](std::int32_t segment) {
    if (count < capacity) out[count] = segment;
    ++count;
  });
  if (count > capacity) return capacity + 1;
  std::sort(out, out + count);
  return count;
}

double PolylineIndex::first_crossing(double y, double z, double dir_y, double dir_z,
                                     double max_distance) const noexcept {
  if (!(std::isfinite(y) && std::isfinite(z) && std::isfinite(dir_y) && std::isfinite(dir_z) &&
        max_distance >= 0.0)) {
    return kInfinity;
  }
  // Clip the half-line to the grid box (slabs).
  double low = 0.0, high = max_distance;
  const double box[2][2] = {{origin_y_, origin_y_ + static_cast<double>(cells_y_) * cell_},
                            {origin_z_, origin_z_ + static_cast<double>(cells_z_) * cell_}};
  const double start[2] = {y, z}, direction[2] = {dir_y, dir_z};
  for (int axis = 0; axis < 2; ++axis) {
    if (std::abs(direction[axis]) < 1e-300) {
      if (start[axis] < box[axis][0] || start[axis] > box[axis][1]) return kInfinity;
      continue;
    }
    const double t0 = (box[axis][0] - start[axis]) / direction[axis];
    const double t1 = (box[axis][1] - start[axis]) / direction[axis];
    low = std::max(low, std::min(t0, t1));
    high = std::min(high, std::max(t0, t1));
  }
  if (low > high) return kInfinity;

  const double entry_y = y + low * dir_y, entry_z = z + low * dir_z;
  long long col = std::clamp(floor_to_cell(entry_y - origin_y_, cell_), 0LL, cells_y_ - 1);
  long long row = std::clamp(floor_to_cell(entry_z - origin_z_, cell_), 0LL, cells_z_ - 1);
  const long long step_col = dir_y > 0.0 ? 1 : -1, step_row = dir_z > 0.0 ? 1 : -1;
  double next_col = kInfinity, next_row = kInfinity, delta_col = kInfinity, delta_row = kInfinity;
  if (dir_y != 0.0) {
    const double boundary = origin_y_ + static_cast<double>(col + (dir_y > 0.0 ? 1 : 0)) * cell_;
    next_col = (boundary - y) / dir_y;
    delta_col = cell_ / std::abs(dir_y);
  }
  if (dir_z != 0.0) {
    const double boundary = origin_z_ + static_cast<double>(row + (dir_z > 0.0 ? 1 : 0)) * cell_;
    next_row = (boundary - z) / dir_z;
    delta_row = cell_ / std::abs(dir_z);
  }

  double best = kInfinity;
  for (;;) {
    const std::size_t cell = static_cast<std::size_t>(row * cells_y_ + col);
    for (std::int32_t k = cell_start_[cell]; k < cell_start_[cell + 1]; ++k) {
      const Entry& entry = cell_entries_[static_cast<std::size_t>(k)];
      const double ay = entry.ay, az = entry.az, ey = entry.ey, ez = entry.ez;
      const double denominator = dir_y * ez - dir_z * ey;  // d x e
      if (std::abs(denominator) <= 1e-14 * std::hypot(ey, ez)) continue;  // parallel
      const double wy = ay - y, wz = az - z;
      const double lambda = (wy * ez - wz * ey) / denominator;   // (w x e) / (d x e)
      const double u = (wy * dir_z - wz * dir_y) / denominator;  // (w x d) / (d x e)
      if (u < -1e-12 || u > 1.0 + 1e-12 || lambda < 0.0 || lambda > max_distance) continue;
      best = std::min(best, lambda);
    }
    const double exit = std::min({next_col, next_row, high});
    if (best <= exit || exit >= high) break;
    if (next_col < next_row) {
      col += step_col;
      next_col += delta_col;
      if (col < 0 || col >= cells_y_) break;
    } else {
      row += step_row;
      next_row += delta_row;
      if (row < 0 || row >= cells_z_) break;
    }
  }
  return best;
}

double PolylineIndex::arc_length_at(const ClosestPoint& point) const noexcept {
  if (point.segment < 0) return 0.0;
  const Eigen::Index i = point.segment;
  return cumulative_[i] + point.t * (cumulative_[i + 1] - cumulative_[i]);
}

}  // namespace psdtrace
