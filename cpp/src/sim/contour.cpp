#include "psdtrace/sim/contour.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include "psdtrace/error.hpp"
#include "common/detail/constants.hpp"
#include "sim/detail/scratch.hpp"

namespace psdtrace {
namespace {

using detail::kPi;


Eigen::Vector2d rotate_ccw(const Eigen::Vector2d& v) { return {-v.y(), v.x()}; }
Eigen::Vector2d rotate_cw(const Eigen::Vector2d& v) { return {v.y(), -v.x()}; }

// Insertion sort of a handful of elements (std::sort on a tiny fixed array trips GCC 12's
// -Warray-bounds).
template <typename T, typename Less>
void sort_few(T* first, std::size_t count, Less less) {
  for (std::size_t i = 1; i < count; ++i) {
    T value = first[i];
    std::size_t j = i;
    for (; j > 0 && less(value, first[j - 1]); --j) first[j] = first[j - 1];
    first[j] = value;
  }
}

}  // namespace

Contour::Contour(const Eigen::Ref<const RowMatrixX2d>& points) {
  const Eigen::Index n = points.rows();
  if (n < 2) check::fail("points", "at least 2 rows", static_cast<double>(n));
  if (!points.allFinite()) throw InvalidArgument("points must be finite");
  points_.resize(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) points_[static_cast<std::size_t>(i)] = points.row(i).transpose();
  const double first_y = points(0, 0), last_y = points(n - 1, 0);
  if (!(first_y != last_y)) {
    throw InvalidArgument(
        "points: the first and last y must differ (the free side, above the curve, is "
        "defined by the direction of travel along y)");
  }
  sigma_ = last_y > first_y ? 1.0 : -1.0;
  const std::size_t segments = static_cast<std::size_t>(n - 1);
  directions_.resize(segments);
  normals_.resize(segments);
  lengths_.resize(segments);
  cumulative_.resize(segments + 1);
  cumulative_[0] = 0.0;
  for (std::size_t i = 0; i < segments; ++i) {
    const Eigen::Vector2d delta = points_[i + 1] - points_[i];
    const double length = delta.norm();
    if (!(length > 0.0)) {
      throw InvalidArgument("points rows " + std::to_string(i) + " and " + std::to_string(i + 1) +
                            " coincide (segments must have a length > 0)");
    }
    lengths_[i] = length;
    directions_[i] = delta / length;
    normals_[i] = sigma_ * rotate_ccw(directions_[i]);
    cumulative_[i + 1] = cumulative_[i] + length;
  }
  // Pseudo-normal of each vertex: the (angle-weighted, in 2D equal-weight) mean of the
  // normals of the segments meeting there. The sign of (p - vertex) . pseudo-normal is the
  // side of p when the vertex is its closest point.
  vertex_normals_.resize(segments + 1);
  vertex_normals_[0] = normals_[0];
  vertex_normals_[segments] = normals_[segments - 1];
  for (std::size_t j = 1; j < segments; ++j) {
    const Eigen::Vector2d sum = normals_[j - 1] + normals_[j];
    const double norm = sum.norm();
    vertex_normals_[j] = norm > 1e-12 ? Eigen::Vector2d(sum / norm) : normals_[j];
  }
  vertex_sharp_.assign(segments + 1, 0);
  const double cos_sharp = std::cos(kSharpCornerAngle);
  for (std::size_t j = 1; j < segments; ++j) vertex_sharp_[j] = directions_[j - 1].dot(directions_[j]) < cos_sharp;
  build_grid();
}

void Contour::build_grid() {
  Eigen::Vector2d lo = points_[0], hi = points_[0];
  for (const Eigen::Vector2d& point : points_) {
    lo = lo.cwiseMin(point);
    hi = hi.cwiseMax(point);
  }
  const double width = hi.x() - lo.x(), height = hi.y() - lo.y();
  const double extent = std::max(width, height);
  const double target = static_cast<double>(std::max<std::size_t>(segment_count(), 16));
  cell_size_ = std::max(std::sqrt(width * height / target), extent / target);
  if (!(cell_size_ > 0.0)) cell_size_ = 1.0;
  grid_origin_ = lo - Eigen::Vector2d::Constant(1e-9 * (1.0 + extent));
  cells_y_ = std::max(1, static_cast<int>(std::ceil((width + 2e-9 * (1.0 + extent)) / cell_size_)));
  cells_z_ = std::max(1, static_cast<int>(std::ceil((height + 2e-9 * (1.0 + extent)) / cell_size_)));
  auto cell_of = [&](double value, double origin, int cells) {
    const int index = static_cast<int>(std::floor((value - origin) / cell_size_));
    return std::min(std::max(index, 0), cells - 1);
  };
  const std::size_t segments = segment_count();
  std::vector<std::int32_t> segment_cells(4 * segments);
  std::vector<std::int32_t> counts(static_cast<std::size_t>(cells_y_) * cells_z_ + 1, 0);
  for (std::size_t s = 0; s < segments; ++s) {
    const Eigen::Vector2d& a = points_[s];
    const Eigen::Vector2d& b = points_[s + 1];
    const int i0 = cell_of(std::min(a.x(), b.x()), grid_origin_.x(), cells_y_);
    const int i1 = cell_of(std::max(a.x(), b.x()), grid_origin_.x(), cells_y_);
    const int j0 = cell_of(std::min(a.y(), b.y()), grid_origin_.y(), cells_z_);
    const int j1 = cell_of(std::max(a.y(), b.y()), grid_origin_.y(), cells_z_);
    segment_cells[4 * s + 0] = i0;
    segment_cells[4 * s + 1] = i1;
    segment_cells[4 * s + 2] = j0;
    segment_cells[4 * s + 3] = j1;
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) ++counts[static_cast<std::size_t>(j) * cells_y_ + i + 1];
  }
  for (std::size_t c = 1; c < counts.size(); ++c) counts[c] += counts[c - 1];
  cell_start_ = counts;
  cell_entries_.resize(static_cast<std::size_t>(cell_start_.back()));
  std::vector<std::int32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t s = 0; s < segments; ++s) {
    const GridEntry entry{points_[s].x(), points_[s].y(), directions_[s].x(), directions_[s].y(), lengths_[s],
                          static_cast<std::int32_t>(s), segment_cells[4 * s + 0], segment_cells[4 * s + 2]};
    for (int j = segment_cells[4 * s + 2]; j <= segment_cells[4 * s + 3]; ++j)
      for (int i = segment_cells[4 * s + 0]; i <= segment_cells[4 * s + 1]; ++i)
        cell_entries_[static_cast<std::size_t>(fill[static_cast<std::size_t>(j) * cells_y_ + i]++)] = entry;
  }
}

Contour Contour::sinusoid(const SinusoidContourOptions& options) {
  check::in_closed("amplitude", options.amplitude, 0.0, 0.05);
  check::positive("period", options.period);
  check::in_closed("y_min", options.y_min, -0.12, 0.12);
  check::in_closed("y_max", options.y_max, -0.12, 0.12);
  if (!(options.y_max > options.y_min)) check::fail("y_max", "> y_min", options.y_max);
  check::at_least("segments", options.segments, 8);
  if (options.segments > 1000000) check::fail("segments", "<= 1000000", options.segments);
  RowMatrixX2d points(options.segments + 1, 2);
  for (int k = 0; k <= options.segments; ++k) {
    // From y_max down to y_min (the paper's direction of travel).
    const double y = options.y_max - (options.y_max - options.y_min) * k / options.segments;
    points(k, 0) = y;
    points(k, 1) = options.amplitude * std::sin(2.0 * kPi * y / options.period);
  }
  return Contour(points);
}

Contour Contour::step90(const Step90ContourOptions& options) {
  check::in_open("height", options.height, 0.0, 0.08 + 1e-15);
  check::positive("block_width", options.block_width);
  check::in_closed("y_min", options.y_min, -0.12, 0.12);
  check::in_closed("y_max", options.y_max, -0.12, 0.12);
  if (!(options.y_max > options.y_min)) check::fail("y_max", "> y_min", options.y_max);
  check::finite("block_centre", options.block_centre);
  const double left = options.block_centre - 0.5 * options.block_width;
  const double right = options.block_centre + 0.5 * options.block_width;
  if (!(left > options.y_min && right < options.y_max)) {
    check::fail("block_width", "such that the block lies strictly inside (y_min, y_max)", options.block_width);
  }
  const double floor = -options.height * options.block_width / (options.y_max - options.y_min);
  const double top = floor + options.height;
  RowMatrixX2d points(6, 2);
  points << options.y_max, floor, right, floor, right, top, left, top, left, floor, options.y_min, floor;
  return Contour(points);
}

Contour::Candidate Contour::nearest_on_segment(std::int64_t segment, const Eigen::Vector2d& p) const noexcept {
  const std::size_t s = static_cast<std::size_t>(segment);
  const Eigen::Vector2d& a = points_[s];
  const Eigen::Vector2d w = p - a;
  const double along = std::min(std::max(w.dot(directions_[s]), 0.0), lengths_[s]);
  const Eigen::Vector2d foot = a + along * directions_[s];
  return {segment, along, (p - foot).squaredNorm()};
}

bool Contour::search(const Eigen::Vector2d& p, double max_distance2, Candidate& best) const noexcept {
  const double fy = (p.x() - grid_origin_.x()) / cell_size_;
  const double fz = (p.y() - grid_origin_.y()) / cell_size_;
  const int ci = static_cast<int>(std::min(std::max(std::floor(fy), 0.0), double(cells_y_ - 1)));
  const int cj = static_cast<int>(std::min(std::max(std::floor(fz), 0.0), double(cells_z_ - 1)));
  // Distance from p to the grid's box: a lower bound for every cell.
  const double gy = std::max({0.0, grid_origin_.x() - p.x(), p.x() - (grid_origin_.x() + cells_y_ * cell_size_)});
  const double gz = std::max({0.0, grid_origin_.y() - p.y(), p.y() - (grid_origin_.y() + cells_z_ * cell_size_)});
  const double box_distance = std::sqrt(gy * gy + gz * gz);
  best.segment = -1;
  best.distance2 = max_distance2;
  const int max_ring = std::max({ci, cells_y_ - 1 - ci, cj, cells_z_ - 1 - cj});
  for (int ring = 0; ring <= max_ring; ++ring) {
    // Any cell at Chebyshev ring distance r from p's (clamped) cell is >= (r - 1) cells away.
    const double bound = std::max(box_distance, (ring - 1) * cell_size_);
    if (ring > 0 && bound * bound >= best.distance2) break;
    const int i0 = ci - ring, i1 = ci + ring, j0 = cj - ring, j1 = cj + ring;
    for (int j = std::max(j0, 0); j <= std::min(j1, cells_z_ - 1); ++j) {
      const bool edge_row = (j == j0 || j == j1);
      for (int i = std::max(i0, 0); i <= std::min(i1, cells_y_ - 1); ++i) {
        if (!edge_row && i != i0 && i != i1) {
          i = std::max(i, i1 - 1);  // jump to the right edge of the ring
          continue;
        }
        const std::size_t cell = static_cast<std::size_t>(j) * cells_y_ + i;
        for (std::int32_t k = cell_start_[cell]; k < cell_start_[cell + 1]; ++k) {
          const Candidate candidate = nearest_on_entry(cell_entries_[static_cast<std::size_t>(k)], p);
          if (candidate.distance2 < best.distance2 ||
              (candidate.distance2 == best.distance2 && best.segment >= 0 && candidate.segment < best.segment)) {
            best = candidate;
          }
        }
      }
    }
  }
  return best.segment >= 0;
}

Contour::Candidate Contour::nearest_on_entry(const GridEntry& entry, const Eigen::Vector2d& p) const noexcept {
  const double wy = p.x() - entry.start_y, wz = p.y() - entry.start_z;
  const double along = std::min(std::max(wy * entry.direction_y + wz * entry.direction_z, 0.0), entry.length);
  const double dy = wy - along * entry.direction_y, dz = wz - along * entry.direction_z;
  return {entry.segment, along, dy * dy + dz * dz};
}

ContourQuery Contour::make_query(const Candidate& best, const Eigen::Vector2d& p) const noexcept {
  ContourQuery query;
  const std::size_t s = static_cast<std::size_t>(best.segment);
  const Eigen::Vector2d& a = points_[s];
  query.segment = best.segment;
  query.closest_point = a + best.along * directions_[s];
  query.arc_length = cumulative_[s] + best.along;
  const double distance = std::sqrt(best.distance2);
  const bool at_start = best.along <= 0.0, at_end = best.along >= lengths_[s];
  query.at_vertex = at_start || at_end;
  if (!query.at_vertex) {
    query.normal = normals_[s];
    const double side = normals_[s].dot(p - query.closest_point);
    query.signed_distance = side >= 0.0 ? distance : -distance;
  } else {
    const std::size_t vertex = at_start ? s : s + 1;
    const Eigen::Vector2d offset = p - query.closest_point;
    const double side = vertex_normals_[vertex].dot(offset);
    const double sign = side >= 0.0 ? 1.0 : -1.0;
    query.signed_distance = sign * distance;
    query.normal = distance > 1e-12 ? Eigen::Vector2d(sign * offset / distance) : vertex_normals_[vertex];
  }
  query.tangent = sigma_ * rotate_cw(query.normal);
  return query;
}

ContourQuery Contour::closest(const Eigen::Vector2d& p) const noexcept {
  Candidate best{};
  search(p, std::numeric_limits<double>::infinity(), best);
  return make_query(best, p);
}

bool Contour::closest_within(const Eigen::Vector2d& p, double max_distance, ContourQuery& out) const noexcept {
  if (!(max_distance >= 0.0)) return false;
  Candidate best{};
  // Slightly above max_distance^2 so a point exactly at max_distance counts.
  if (!search(p, max_distance * max_distance * (1.0 + 1e-12) + 1e-300, best)) return false;
  out = make_query(best, p);
  return true;
}

void Contour::touch_candidate(const Candidate& candidate, const Eigen::Vector2d& p, ContourQuery* minima,
                              std::size_t& found, bool& inside) const noexcept {
  const std::int64_t s = candidate.segment;
  const std::int64_t last = static_cast<std::int64_t>(segment_count()) - 1;
  const double length = lengths_[static_cast<std::size_t>(s)];
  bool local_minimum = false;
  if (candidate.along > 0.0 && candidate.along < length) {
    local_minimum = true;  // interior foot: the distance along the segment is convex
  } else if (candidate.along <= 0.0) {
    // Vertex s: a minimum when the previous segment also ends there (or none exists).
    local_minimum = (s == 0) || nearest_on_segment(s - 1, p).along >= lengths_[static_cast<std::size_t>(s) - 1];
  } else {
    local_minimum = (s == last);  // the far end; inner vertices belong to segment s + 1
  }
  if (!local_minimum) return;
  const ContourQuery query = make_query(candidate, p);
  inside = inside || query.signed_distance < 0.0;
  if (found < kTouchBuffer) ::new (static_cast<void*>(minima + found++)) ContourQuery(query);
}

std::size_t Contour::touching(const Eigen::Vector2d& p, double radius, ContourQuery* out,
                              std::size_t capacity) const noexcept {
  if (!(radius > 0.0) || !p.allFinite()) return 0;
  auto cell_of = [&](double value, double origin, int cells) {
    const double f = std::floor((value - origin) / cell_size_);
    return static_cast<int>(std::min(std::max(f, 0.0), double(cells - 1)));
  };
  // Cells of the disc's bounding box (clamped: segments outside the grid do not exist).
  const int qi0 = cell_of(p.x() - radius, grid_origin_.x(), cells_y_);
  const int qi1 = cell_of(p.x() + radius, grid_origin_.x(), cells_y_);
  const int qj0 = cell_of(p.y() - radius, grid_origin_.y(), cells_z_);
  const int qj1 = cell_of(p.y() + radius, grid_origin_.y(), cells_z_);
  const double radius2 = radius * radius;
  detail::Scratch<ContourQuery, kTouchBuffer> minima;
  std::size_t found = 0;
  bool inside = false;
  for (int j = qj0; j <= qj1; ++j) {
    for (int i = qi0; i <= qi1; ++i) {
      const std::size_t cell = static_cast<std::size_t>(j) * cells_y_ + i;
      for (std::int32_t k = cell_start_[cell]; k < cell_start_[cell + 1]; ++k) {
        const GridEntry& entry = cell_entries_[static_cast<std::size_t>(k)];
        // Visit each segment once: in the first cell of (its box) x (the query box).
        if (i != std::max(qi0, entry.first_i) || j != std::max(qj0, entry.first_j)) continue;
        const Candidate candidate = nearest_on_entry(entry, p);
        if (!(candidate.distance2 < radius2)) continue;
        touch_candidate(candidate, p, minima.data(), found, inside);
      }
    }
  }
  return touching_result(p, radius, minima.data(), found, inside, out, capacity);
}

std::size_t Contour::touching(const Eigen::Vector2d& p, double radius, ContourQuery* out, std::size_t capacity,
                              TouchCache& cache) const noexcept {
  if (!(radius > 0.0) || !p.allFinite()) return 0;
  if (!cache.valid || cache.radius != radius || !((p - cache.centre).squaredNorm() <= cache.margin * cache.margin)) {
    // Gather every segment within radius + margin of p (a little more, for rounding).
    ++cache.gathered;
    cache.valid = false;
    cache.radius = radius;
    cache.margin = radius / 20.0;
    cache.centre = p;
    cache.count = 0;
    const double reach = (radius + cache.margin) * (1.0 + 1e-9);
    bool overflow = false;
    auto cell_of = [&](double value, double origin, int cells) {
      const double f = std::floor((value - origin) / cell_size_);
      return static_cast<int>(std::min(std::max(f, 0.0), double(cells - 1)));
    };
    const int qi0 = cell_of(p.x() - reach, grid_origin_.x(), cells_y_);
    const int qi1 = cell_of(p.x() + reach, grid_origin_.x(), cells_y_);
    const int qj0 = cell_of(p.y() - reach, grid_origin_.y(), cells_z_);
    const int qj1 = cell_of(p.y() + reach, grid_origin_.y(), cells_z_);
    for (int j = qj0; j <= qj1 && !overflow; ++j) {
      for (int i = qi0; i <= qi1 && !overflow; ++i) {
        const std::size_t cell = static_cast<std::size_t>(j) * cells_y_ + i;
        for (std::int32_t k = cell_start_[cell]; k < cell_start_[cell + 1]; ++k) {
          const GridEntry& entry = cell_entries_[static_cast<std::size_t>(k)];
          if (i != std::max(qi0, entry.first_i) || j != std::max(qj0, entry.first_j)) continue;
          if (!(nearest_on_entry(entry, p).distance2 < reach * reach)) continue;
          if (cache.count == TouchCache::capacity) {
            overflow = true;
            break;
          }
          cache.segments[cache.count++] = entry.segment;
        }
      }
    }
    if (overflow) return touching(p, radius, out, capacity);
    sort_few(cache.segments.data(), cache.count, [](std::int32_t a, std::int32_t b) { return a < b; });
    cache.valid = true;
  }
  const double radius2 = radius * radius;
  detail::Scratch<ContourQuery, kTouchBuffer> minima;
  std::size_t found = 0;
  bool inside = false;
  for (std::size_t k = 0; k < cache.count; ++k) {
    const std::size_t s = static_cast<std::size_t>(cache.segments[k]);
    // The grid entry's numbers (nearest_on_entry's arithmetic, bit for bit).
    const GridEntry entry{points_[s].x(), points_[s].y(), directions_[s].x(), directions_[s].y(), lengths_[s],
                          cache.segments[k], 0, 0};
    const Candidate candidate = nearest_on_entry(entry, p);
    if (!(candidate.distance2 < radius2)) continue;
    touch_candidate(candidate, p, minima.data(), found, inside);
  }
  return touching_result(p, radius, minima.data(), found, inside, out, capacity);
}

std::size_t Contour::touching_result(const Eigen::Vector2d& p, double radius, ContourQuery* minima,
                                     std::size_t found, bool inside, ContourQuery* out,
                                     std::size_t capacity) const noexcept {
  const double radius2 = radius * radius;
  if (found == 0 || capacity == 0) return 0;
  // A centre inside the material: the disc is through the surface, and only the closest
  // point (the way out) is a meaningful contact.
  if (inside) {
    ::new (static_cast<void*>(out)) ContourQuery(closest(p));
    return 1;
  }
  // Merge minima of one contact patch: consecutive along the contour, joined by vertices
  // that are all inside the disc and none of them a sharp corner (discretisation ripples of
  // a concave stretch). Keep the closer one.
  sort_few(minima, found, [](const ContourQuery& a, const ContourQuery& b) { return a.arc_length < b.arc_length; });
  std::size_t kept = 0;
  for (std::size_t k = 0; k < found; ++k) {
    if (kept > 0) {
      ContourQuery& previous = minima[kept - 1];
      bool joined = true;
      const std::int64_t first_vertex = previous.segment + 1;
      const std::int64_t last_vertex = minima[k].at_vertex && minima[k].arc_length <= cumulative_[static_cast<std::size_t>(minima[k].segment)]
                                           ? minima[k].segment - 1
                                           : minima[k].segment;
      for (std::int64_t v = first_vertex; v <= last_vertex && joined; ++v) {
        const std::size_t vertex = static_cast<std::size_t>(v);
        joined = !vertex_sharp_[vertex] && (points_[vertex] - p).squaredNorm() < radius2;
      }
      if (joined) {
        if (minima[k].signed_distance < previous.signed_distance) previous = minima[k];
        continue;
      }
    }
    minima[kept++] = minima[k];
  }
  // Deepest first.
  sort_few(minima, kept, [](const ContourQuery& a, const ContourQuery& b) {
              return a.signed_distance < b.signed_distance ||
                     (a.signed_distance == b.signed_distance && a.arc_length < b.arc_length);
            });
  const std::size_t count = std::min(kept, capacity);
  // Constructed in place: `out` may be unconstructed scratch (ContactModel's); a live element is
  // simply replaced (ContourQuery is trivially destructible).
  for (std::size_t k = 0; k < count; ++k) ::new (static_cast<void*>(out + k)) ContourQuery(minima[k]);
  return count;
}

Eigen::Vector2d Contour::point_at(double s) const noexcept {
  const double clamped = std::min(std::max(s, 0.0), length());
  const auto it = std::upper_bound(cumulative_.begin(), cumulative_.end(), clamped);
  std::size_t segment = static_cast<std::size_t>(std::max<std::ptrdiff_t>(it - cumulative_.begin() - 1, 0));
  segment = std::min(segment, segment_count() - 1);
  const double along = std::min(clamped - cumulative_[segment], lengths_[segment]);
  return points_[segment] + along * directions_[segment];
}

void Contour::copy_points(Eigen::Ref<RowMatrixX2d> out) const {
  if (out.rows() != static_cast<Eigen::Index>(points_.size())) {
    throw InvalidArgument("copy_points: out must have " + std::to_string(points_.size()) + " rows");
  }
  for (std::size_t i = 0; i < points_.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = points_[i].transpose();
}

void Contour::closest_batch(const Eigen::Ref<const RowMatrixX2d>& points, Eigen::Ref<RowMatrixX2d> closest_points,
                            Eigen::Ref<RowMatrixX2d> normals, Eigen::Ref<RowMatrixX2d> tangents,
                            Eigen::Ref<Eigen::VectorXd> signed_distances,
                            Eigen::Ref<Eigen::VectorXd> arc_lengths) const {
  const Eigen::Index n = points.rows();
  if (closest_points.rows() != n || normals.rows() != n || tangents.rows() != n ||
      signed_distances.size() != n || arc_lengths.size() != n) {
    throw InvalidArgument("closest_batch: every output must have as many rows as points (" +
                          std::to_string(n) + ")");
  }
  if (!points.allFinite()) throw InvalidArgument("points must be finite");
  for (Eigen::Index row = 0; row < n; ++row) {
    const ContourQuery query = closest(points.row(row).transpose());
    closest_points.row(row) = query.closest_point.transpose();
    normals.row(row) = query.normal.transpose();
    tangents.row(row) = query.tangent.transpose();
    signed_distances(row) = query.signed_distance;
    arc_lengths(row) = query.arc_length;
  }
}

}  // namespace psdtrace
