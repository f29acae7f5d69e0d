// Metrics against the true contour: point-to-curve, Hausdorff, discrete Fréchet, corners.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "metrics/detail/polyline_check.hpp"
#include "psdtrace/error.hpp"
#include "psdtrace/metrics.hpp"
#include "psdtrace/recovery.hpp"
#include "common/detail/constants.hpp"

namespace psdtrace {

namespace {

using detail::kPi;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kMaxFrechetCells = 4.0e9;

// max over the vertices of `points` (and, with densify, points along its segments) of the
// distance to `curve`.
double oriented_hausdorff(const Eigen::Ref<const RowMatrixX2d>& points, const PolylineIndex& curve,
                          double densify) {
  double worst = 0.0;
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    worst = std::max(worst, curve.closest(points(i, 0), points(i, 1)).distance);
  }
  if (densify > 0.0) {
    const long long parts = std::max(1LL, static_cast<long long>(std::floor(1.0 / densify + 0.5)));
    for (Eigen::Index i = 1; i < points.rows(); ++i) {
      const double step_y = (points(i, 0) - points(i - 1, 0)) / static_cast<double>(parts);
      const double step_z = (points(i, 1) - points(i - 1, 1)) / static_cast<double>(parts);
      for (long long k = 1; k < parts; ++k) {
        const double y = points(i - 1, 0) + static_cast<double>(k) * step_y;
        const double z = points(i - 1, 1) + static_cast<double>(k) * step_z;
        worst = std::max(worst, curve.closest(y, z).distance);
      }
    }
  }
  return worst;
}

void check_densify(double densify) {
  if (!(std::isfinite(densify) && densify >= 0.0 && densify <= 1.0)) {
    check::fail("hausdorff_densify", "0 (vertices only) or in (0, 1]", densify);
  }
}

// Points resample_by_spacing() gives for this length (the bound used before resampling).
double spacing_count(double length, double spacing) { return std::ceil(length / spacing) + 1.0; }

}  // namespace

void closest_points(const Eigen::Ref<const RowMatrixX2d>& points, const PolylineIndex& curve,
                    Eigen::Ref<Eigen::VectorXd> distance, Eigen::Ref<RowMatrixX2d> closest) {
  if (distance.size() != points.rows() || closest.rows() != points.rows()) {
    throw InvalidArgument("distance and closest must have as many rows as points (" +
                          std::to_string(points.rows()) + ")");
  }
  if (!points.allFinite()) throw InvalidArgument("points must be finite (found NaN or inf)");
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const ClosestPoint nearest = curve.closest(points(i, 0), points(i, 1));
    distance[i] = nearest.distance;
    closest(i, 0) = nearest.y;
    closest(i, 1) = nearest.z;
  }
}

double hausdorff_distance(const Eigen::Ref<const RowMatrixX2d>& a,
                          const Eigen::Ref<const RowMatrixX2d>& b, double densify) {
  if (!(std::isfinite(densify) && densify >= 0.0 && densify <= 1.0)) {
    check::fail("densify", "0 (vertices only) or in (0, 1]", densify);
  }
  const PolylineIndex curve_a(a, "a"), curve_b(b, "b");
  return std::max(oriented_hausdorff(a, curve_b, densify), oriented_hausdorff(b, curve_a, densify));
}

double discrete_frechet_distance(const Eigen::Ref<const RowMatrixX2d>& a,
                                 const Eigen::Ref<const RowMatrixX2d>& b) {
  if (a.rows() < 1) throw InvalidArgument("a must have at least 1 point (got 0)");
  if (b.rows() < 1) throw InvalidArgument("b must have at least 1 point (got 0)");
  if (!a.allFinite()) throw InvalidArgument("a must be finite (found NaN or inf)");
  if (!b.allFinite()) throw InvalidArgument("b must be finite (found NaN or inf)");
  if (static_cast<double>(a.rows()) * static_cast<double>(b.rows()) > kMaxFrechetCells) {
    throw InvalidArgument("a and b are too long for the discrete Fréchet distance (" +
                          std::to_string(a.rows()) + " x " + std::to_string(b.rows()) +
                          " > 4e9 cells)");
  }
  // Anti-diagonal wavefront: the cells (i, j) with i + j = k depend only on diagonals k - 1
  // and k - 2, so each diagonal is one vectorisable loop. Rows run over the longer sequence
  // (read in place, row-major), the diagonals are indexed by the reversed column r = m-1-j of
  // the shorter one (copied reversed): along a diagonal i = k - m + 1 + r increases with r.
  // Memory: three diagonals and the reversed copy, O(min(n, m)); squared distances throughout.
  const bool a_longer = a.rows() >= b.rows();
  const auto& rows = a_longer ? a : b;
  const auto& columns = a_longer ? b : a;
  const Eigen::Index n = rows.rows(), m = columns.rows();
  const Eigen::VectorXd column_y = columns.col(0).reverse(), column_z = columns.col(1).reverse();
  const Eigen::Index row_stride = rows.outerStride();
  constexpr double inf = std::numeric_limits<double>::infinity();
  // diagonal[r] = coupling of cell (k - m + 1 + r, m - 1 - r); index m is a +inf sentinel (j = -1).
  std::vector<double> storage(3 * static_cast<std::size_t>(m + 1), inf);
  double* current = storage.data();
  double* previous = current + (m + 1);
  double* before = previous + (m + 1);
  {
    const double dy = rows(0, 0) - columns(0, 0), dz = rows(0, 1) - columns(0, 1);
    current[m - 1] = dy * dy + dz * dz;  // k = 0: cell (0, 0)
  }
  for (Eigen::Index k = 1; k <= n + m - 2; ++k) {
    std::swap(before, previous);  // before <- k - 2, previous <- k - 1
    std::swap(previous, current);
    const Eigen::Index first_j = std::max<Eigen::Index>(0, k - n + 1), last_j = std::min<Eigen::Index>(k, m - 1);
    const Eigen::Index first = m - 1 - last_j, last = m - 1 - first_j;  // range of r
    // Row i = offset + r, read in place with the row stride.
    const Eigen::Index offset = k - m + 1;
    const double* ry = rows.data() + offset * row_stride;
    const double* cy = column_y.data();
    const double* cz = column_z.data();
    const double* up = previous;            // (i - 1, j)      at previous[r]
    const double* left = previous + 1;      // (i, j - 1)      at previous[r + 1]
    const double* diagonal = before + 1;    // (i - 1, j - 1)  at before[r + 1]
    double* out = current;
    for (Eigen::Index r = first; r <= last; ++r) {
      const double dy = ry[r * row_stride] - cy[r], dz = ry[r * row_stride + 1] - cz[r];
      const double squared = dy * dy + dz * dz;
      const double reach = std::min(std::min(up[r], left[r]), diagonal[r]);
      out[r] = std::max(squared, reach);
    }
    // Keep the cell just below this diagonal's range at +inf for the next two diagonals.
    if (first >= 1) out[first - 1] = inf;
  }
  return std::sqrt(current[0]);  // cell (n - 1, m - 1): r = 0
}

double frechet_distance(const Eigen::Ref<const RowMatrixX2d>& a,
                        const Eigen::Ref<const RowMatrixX2d>& b, double spacing) {
  check::positive("spacing", spacing);
  const PolylineIndex curve_a(a, "a"), curve_b(b, "b");
  detail::check_positive_length("a", curve_a.length());
  detail::check_positive_length("b", curve_b.length());
  const double cells = (spacing_count(curve_a.length(), spacing)) *
                       (spacing_count(curve_b.length(), spacing));
  if (!(cells <= kMaxFrechetCells)) check::fail("spacing", "large enough for <= 4e9 Fréchet cells", spacing);
  return discrete_frechet_distance(resample_by_spacing(a, spacing), resample_by_spacing(b, spacing));
}

std::vector<Eigen::Index> find_corners(const Eigen::Ref<const RowMatrixX2d>& polyline, double angle) {
  detail::check_polyline_points("polyline", polyline);
  check::in_open("corner_angle", angle, 0.0, kPi);
  std::vector<Eigen::Index> corners;
  const Eigen::Index count = polyline.rows();
  // Previous distinct point before i, next distinct point after i.
  Eigen::Index previous = 0;
  for (Eigen::Index i = 1; i + 1 < count; ++i) {
    if (polyline.row(i) == polyline.row(previous)) continue;
    Eigen::Index next = i + 1;
    while (next < count && polyline.row(next) == polyline.row(i)) ++next;
    if (next >= count) break;
    const double in_y = polyline(i, 0) - polyline(previous, 0), in_z = polyline(i, 1) - polyline(previous, 1);
    const double out_y = polyline(next, 0) - polyline(i, 0), out_z = polyline(next, 1) - polyline(i, 1);
    const double turn = std::atan2(std::abs(in_y * out_z - in_z * out_y), in_y * out_y + in_z * out_z);
    if (turn > angle) corners.push_back(i);
    previous = i;
  }
  return corners;
}

struct TruthComparison::Prepared {
  RowMatrixX2d compared;
  std::vector<Eigen::Index> corners;
  RowMatrixX2d corner_point;
  std::vector<UnreachableStretch> unreachable;
  double span_start = 0.0, span_end = 0.0;
};

namespace {

void check_metrics_options(const ContourMetricsOptions& options) {
  check::positive("frechet_spacing", options.frechet_spacing);
  check_densify(options.hausdorff_densify);
  check::in_open("corner_angle", options.corner_angle, 0.0, kPi);
  check::positive("corner_window", options.corner_window);
  check::non_negative("probe_radius", options.probe_radius);
  check::non_negative("probe_min_depth", options.probe_min_depth);
}

}  // namespace

// The compared truth: probe-reachable on the whole truth, then cut to the span (arc lengths
// along the sharp truth); corners on the sharp truth cut to the same span.
TruthComparison::Prepared TruthComparison::prepare(const Eigen::Ref<const RowMatrixX2d>& truth, const ContourMetricsOptions& options,
                                                             const Eigen::Ref<const RowMatrixX2d>* traced, double margin) {
  check_metrics_options(options);
  const PolylineIndex sharp(truth, "truth");
  detail::check_positive_length("truth", sharp.length());
  TruthComparison::Prepared prepared;
  prepared.span_start = 0.0;
  prepared.span_end = sharp.length();
  if (traced != nullptr) {
    check::non_negative("margin", margin);
    const Eigen::Vector2d span = covered_span(sharp, *traced);
    prepared.span_start = std::max(0.0, span[0] - margin);
    prepared.span_end = std::min(sharp.length(), span[1] + margin);
    if (!(prepared.span_end > prepared.span_start)) {
      throw InvalidArgument("traced: the traced points cover no length of the truth (all project to arc length " +
                            std::to_string(span[0]) + " m)");
    }
  }
  const bool whole = prepared.span_start == 0.0 && prepared.span_end == sharp.length();
  const RowMatrixX2d sharp_span = whole ? RowMatrixX2d(truth) : cut_to_span(truth, prepared.span_start, prepared.span_end);
  prepared.corners = find_corners(sharp_span, options.corner_angle);
  prepared.corner_point.resize(static_cast<Eigen::Index>(prepared.corners.size()), 2);
  for (std::size_t c = 0; c < prepared.corners.size(); ++c) {
    prepared.corner_point.row(static_cast<Eigen::Index>(c)) = sharp_span.row(prepared.corners[c]);
  }
  if (options.probe_radius > 0.0) {
    ProbeReachOptions reach_options;
    reach_options.material_side = options.material_side;
    reach_options.min_depth = options.probe_min_depth;
    const ProbeReach reach = probe_reachable(truth, options.probe_radius, reach_options);
    for (const UnreachableStretch& stretch : reach.unreachable) {
      if (stretch.end > prepared.span_start && stretch.start < prepared.span_end) prepared.unreachable.push_back(stretch);
    }
    if (whole) {
      prepared.compared = reach.curve;
    } else {
      const PolylineIndex reachable(reach.curve, "reachable truth");
      const Eigen::Index last = sharp_span.rows() - 1;
      const double s0 = reachable.arc_length_at(reachable.closest(sharp_span(0, 0), sharp_span(0, 1)));
      const double s1 = reachable.arc_length_at(reachable.closest(sharp_span(last, 0), sharp_span(last, 1)));
      prepared.compared = cut_to_span(reach.curve, std::min(s0, s1), std::max(s0, s1));
    }
  } else {
    prepared.compared = sharp_span;
  }
  return prepared;
}

TruthComparison::TruthComparison(const ContourMetricsOptions& options, Prepared&& prepared)
    : options_(options), truth_(prepared.compared, "truth") {
  detail::check_positive_length("truth", truth_.length());
  corners_ = std::move(prepared.corners);
  corner_point_ = std::move(prepared.corner_point);
  unreachable_ = std::move(prepared.unreachable);
  span_start_ = prepared.span_start;
  span_end_ = prepared.span_end;
  double previous = 0.0;
  for (Eigen::Index c = 0; c < corner_point_.rows(); ++c) {
    const double s = truth_.arc_length_at(truth_.closest(corner_point_(c, 0), corner_point_(c, 1)));
    previous = std::max(previous, s);  // non-decreasing, for the window search
    corner_station_.push_back(previous);
  }
}

TruthComparison::TruthComparison(const Eigen::Ref<const RowMatrixX2d>& truth, const ContourMetricsOptions& options)
    : TruthComparison(options, prepare(truth, options, nullptr, 0.0)) {}

TruthComparison::TruthComparison(const Eigen::Ref<const RowMatrixX2d>& truth, const ContourMetricsOptions& options,
                                 const Eigen::Ref<const RowMatrixX2d>& traced, double margin)
    : TruthComparison(options, prepare(truth, options, &traced, margin)) {}

ContourMetrics TruthComparison::evaluate(const Eigen::Ref<const RowMatrixX2d>& recovered) const {
  const PolylineIndex recovered_curve(recovered, "recovered");
  detail::check_positive_length("recovered", recovered_curve.length());
  const double cells =
      (spacing_count(truth_.length(), options_.frechet_spacing)) *
      (spacing_count(recovered_curve.length(), options_.frechet_spacing));
  if (!(cells <= kMaxFrechetCells)) {
    check::fail("frechet_spacing", "large enough for <= 4e9 Fréchet cells", options_.frechet_spacing);
  }

  ContourMetrics result;
  const Eigen::Index count = recovered.rows();
  result.point_count = count;
  result.corner_index = corners_;
  result.corner_point = corner_point_;
  result.unreachable = unreachable_;
  result.span_start = span_start_;
  result.span_end = span_end_;
  result.truth_length = truth_.length();
  const std::vector<double>& corner_station = corner_station_;
  result.corner_excursion.assign(corners_.size(), kNaN);

  double sum_squared = 0.0, sum_y = 0.0, sum_z = 0.0, worst = 0.0;
  for (Eigen::Index i = 0; i < count; ++i) {
    const double y = recovered(i, 0), z = recovered(i, 1);
    const ClosestPoint nearest = truth_.closest(y, z);
    sum_squared += nearest.distance * nearest.distance;
    sum_y += y - nearest.y;
    sum_z += z - nearest.z;
    worst = std::max(worst, nearest.distance);
    if (!corner_station.empty()) {
      const double s = truth_.arc_length_at(nearest);
      auto first = std::lower_bound(corner_station.begin(), corner_station.end(), s - options_.corner_window);
      for (auto it = first; it != corner_station.end() && *it <= s + options_.corner_window; ++it) {
        double& excursion = result.corner_excursion[static_cast<std::size_t>(it - corner_station.begin())];
        if (!(excursion >= nearest.distance)) excursion = nearest.distance;  // NaN-aware max
      }
    }
  }
  const double n = static_cast<double>(count);
  result.rms = std::sqrt(sum_squared / n);
  result.max = worst;
  result.mean_offset_y = sum_y / n;
  result.mean_offset_z = sum_z / n;
  result.corner_overshoot = kNaN;
  for (double excursion : result.corner_excursion) {
    if (std::isfinite(excursion) && !(result.corner_overshoot >= excursion)) result.corner_overshoot = excursion;
  }
  result.hausdorff =
      std::max(oriented_hausdorff(recovered, truth_, options_.hausdorff_densify),
               oriented_hausdorff(truth_.points(), recovered_curve, options_.hausdorff_densify));
  // Both curves the same way: the recovered one runs against the truth when its last point
  // projects to a smaller arc length along the truth than its first.
  const Eigen::Index last = count - 1;
  const double s_first = truth_.arc_length_at(truth_.closest(recovered(0, 0), recovered(0, 1)));
  const double s_last = truth_.arc_length_at(truth_.closest(recovered(last, 0), recovered(last, 1)));
  result.reversed = options_.orient_frechet && s_last < s_first;
  RowMatrixX2d resampled = resample_by_spacing(recovered, options_.frechet_spacing);
  if (result.reversed) resampled = resampled.colwise().reverse().eval();
  result.frechet = discrete_frechet_distance(resampled, resample_by_spacing(truth_.points(), options_.frechet_spacing));
  return result;
}

ContourMetrics contour_metrics(const Eigen::Ref<const RowMatrixX2d>& recovered,
                               const Eigen::Ref<const RowMatrixX2d>& truth,
                               const ContourMetricsOptions& options) {
  return TruthComparison(truth, options).evaluate(recovered);
}

}  // namespace psdtrace
