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

namespace {
const Eigen::Ref<const RowMatrixX2d>& checked_points(const Eigen::Ref<const RowMatrixX2d>& points) {
  if (points.rows() < 2) check::fail("points", "at least 2 rows", static_cast<double>(points.rows()));
  if (!points.allFinite()) throw InvalidArgument("points must be finite");
  return points;
}
}  // namespace

Contour::Contour(const Eigen::Ref<const RowMatrixX2d>& points) : index_(checked_points(points), "points") {
  const Eigen::Index n = points.rows();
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
  // The index finds the segment; the contour's own arithmetic (nearest_on_segment, as in
  // touching) gives the point on it.
  const ClosestPoint nearest = index_.closest(p.x(), p.y());
  return make_query(nearest_on_segment(std::max<std::int64_t>(nearest.segment, 0), p), p);
}

bool Contour::closest_within(const Eigen::Vector2d& p, double max_distance, ContourQuery& out) const noexcept {
  ClosestPoint nearest;
  if (!index_.closest_within(p.x(), p.y(), max_distance, nearest)) return false;
  out = make_query(nearest_on_segment(nearest.segment, p), p);
  return true;
}

inline void Contour::touch_candidate(const Candidate& candidate, const Eigen::Vector2d& p, ContourQuery* minima,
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
  if (found < kTouchBuffer) {  // built in its slot
    const ContourQuery& query = *::new (static_cast<void*>(minima + found++)) ContourQuery(make_query(candidate, p));
    inside = inside || query.signed_distance < 0.0;
  } else {
    inside = inside || make_query(candidate, p).signed_distance < 0.0;
  }
}

std::size_t Contour::touching(const Eigen::Vector2d& p, double radius, ContourQuery* out,
                              std::size_t capacity) const noexcept {
  if (!(radius > 0.0) || !p.allFinite()) return 0;
  const double radius2 = radius * radius;
  detail::Scratch<ContourQuery, kTouchBuffer> minima;
  std::size_t found = 0;
  bool inside = false;
  auto examine = [&](std::int64_t segment) {
    const Candidate candidate = nearest_on_segment(segment, p);
    if (candidate.distance2 < radius2) touch_candidate(candidate, p, minima.data(), found, inside);
  };
  index_.for_each_segment_near(p.x(), p.y(), radius, examine);
  return touching_result(p, radius, minima.data(), found, inside, out, capacity);
}

std::size_t Contour::touching(const Eigen::Vector2d& p, double radius, ContourQuery* out, std::size_t capacity,
                              TouchCache& cache) const noexcept {
  if (!(radius > 0.0) || !p.allFinite()) return 0;
  double moved2 = (p - cache.centre).squaredNorm();
  if (!cache.valid || cache.radius != radius || !(moved2 <= cache.margin * cache.margin)) {
    // Gather every segment within radius + margin of p (a little more, for rounding), with its
    // distance from p less radius, nearest first.
    ++cache.gathered;
    cache.valid = false;
    cache.radius = radius;
    cache.margin = radius / 20.0;
    cache.centre = p;
    cache.count = 0;
    moved2 = 0.0;
    const double reach = (radius + cache.margin) * (1.0 + 1e-9);
    bool overflow = false;
    index_.for_each_segment_near(p.x(), p.y(), reach, [&](std::int32_t segment) {
      if (overflow) return;
      const double distance2 = nearest_on_segment(segment, p).distance2;
      if (!(distance2 < reach * reach)) return;
      if (cache.count == TouchCache::capacity) {
        overflow = true;
        return;
      }
      cache.segments[cache.count] = segment;
      cache.clearance[cache.count++] = std::sqrt(distance2) - radius * (1.0 + 1e-9);
    });
    if (overflow) return touching(p, radius, out, capacity);
    // Nearest first (ties by segment): insertion sort of both arrays together.
    for (std::size_t i = 1; i < cache.count; ++i) {
      const double c = cache.clearance[i];
      const std::int32_t segment = cache.segments[i];
      std::size_t j = i;
      for (; j > 0 && (c < cache.clearance[j - 1] || (c == cache.clearance[j - 1] && segment < cache.segments[j - 1]));
           --j) {
        cache.clearance[j] = cache.clearance[j - 1];
        cache.segments[j] = cache.segments[j - 1];
      }
      cache.clearance[j] = c;
      cache.segments[j] = segment;
    }
    cache.valid = true;
  }
  // A segment at distance D from the centre is at least D - |p - centre| from p: with
  // clearance = D - radius (less a picometre-scale allowance for the rounding of the distances,
  // made at the gathering) > |p - centre| it is beyond radius of p, and so is every later one.
  // Compared squared (no square root per query), |p - centre|^2 rounded up.
  const double limit2 = moved2 * (1.0 + 1e-9);
  const double radius2 = radius * radius;
  detail::Scratch<ContourQuery, kTouchBuffer> minima;
  std::size_t found = 0;
  bool inside = false;
  for (std::size_t k = 0; k < cache.count; ++k) {
    const double clearance = cache.clearance[k];
    if (clearance > 0.0 && clearance * clearance > limit2) break;
    const Candidate candidate = nearest_on_segment(cache.segments[k], p);  // touching()'s arithmetic
    if (!(candidate.distance2 < radius2)) continue;
    touch_candidate(candidate, p, minima.data(), found, inside);
    // More minima than the buffer holds: which are kept depends on the order they are met in,
    // so take the plain query's (a contour folded many times under the disc; rare).
    if (found == kTouchBuffer) return touching(p, radius, out, capacity);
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
  if (found == 1) {  // one contact (the common case): nothing to merge or order
    ::new (static_cast<void*>(out)) ContourQuery(minima[0]);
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
