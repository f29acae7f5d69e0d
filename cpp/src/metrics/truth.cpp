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
constexpr double kFrechetBandMinCells = 4096.0;  // smaller tables: the table is as fast
constexpr double kInf = std::numeric_limits<double>::infinity();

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

namespace {

using Points = Eigen::Ref<const RowMatrixX2d>;

// Squared distance of rows(i) and columns(j): the one formula the table and the band use, so
// both compare the same numbers (the distance is one of them, found exactly).
inline double squared_norm(double dy, double dz) noexcept { return dy * dy + dz * dz; }
inline double cell(const Points& rows, const Points& columns, Eigen::Index i, Eigen::Index j) noexcept {
  return squared_norm(rows(i, 0) - columns(j, 0), rows(i, 1) - columns(j, 1));
}

// The whole table by anti-diagonals, O(n m): the cells (i, j) with i + j = k depend only on
// diagonals k - 1 and k - 2, so each diagonal is one vectorisable loop. Rows run over the longer
// sequence (read in place, row-major), the diagonals are indexed by the reversed column
// r = m-1-j of the shorter one (copied reversed): along a diagonal i = k - m + 1 + r increases
// with r. Memory: three diagonals and the reversed copy, O(m). Returns the squared distance.
double squared_frechet_table(const Points& rows, const Points& columns) {
  const Eigen::Index n = rows.rows(), m = columns.rows();
  const Eigen::VectorXd column_y = columns.col(0).reverse(), column_z = columns.col(1).reverse();
  const Eigen::Index row_stride = rows.outerStride();
  constexpr double inf = std::numeric_limits<double>::infinity();
  // diagonal[r] = coupling of cell (k - m + 1 + r, m - 1 - r); index m is a +inf sentinel (j = -1).
  std::vector<double> storage(3 * static_cast<std::size_t>(m + 1), inf);
  double* current = storage.data();
  double* previous = current + (m + 1);
  double* before = previous + (m + 1);
  current[m - 1] = cell(rows, columns, 0, 0);  // k = 0: cell (0, 0)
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
      const double squared = squared_norm(ry[r * row_stride] - cy[r], ry[r * row_stride + 1] - cz[r]);
      const double reach = std::min(std::min(up[r], left[r]), diagonal[r]);
      out[r] = std::max(squared, reach);
    }
    // Keep the cell just below this diagonal's range at +inf for the next two diagonals.
    if (first >= 1) out[first - 1] = inf;
  }
  return current[0];  // cell (n - 1, m - 1): r = 0
}

// A bound from one coupling: from (0, 0) to (n-1, m-1), each step to the nearest of the next
// cells (diagonal on a tie). Its largest cell is >= the distance (the distance is the least over
// all couplings). O(n + m).
double squared_greedy_coupling(const Points& rows, const Points& columns) noexcept {
  const Eigen::Index n = rows.rows(), m = columns.rows();
  Eigen::Index i = 0, j = 0;
  double worst = cell(rows, columns, 0, 0);
  while (i < n - 1 || j < m - 1) {
    const double diagonal = (i < n - 1 && j < m - 1) ? cell(rows, columns, i + 1, j + 1) : kInf;
    const double down = i < n - 1 ? cell(rows, columns, i + 1, j) : kInf;
    const double right = j < m - 1 ? cell(rows, columns, i, j + 1) : kInf;
    double next = diagonal;
    if (down < next && down <= right) {
      next = down;
      ++i;
    } else if (right < next) {
      next = right;
      ++j;
    } else {
      ++i;
      ++j;
    }
    worst = std::max(worst, next);
  }
  return worst;
}

// The table's recurrence over the cells that can matter when the distance is <= sqrt(bound2):
// a cell farther apart than that is +inf (no coupling through it is within the bound), and each
// row is computed only from the first cell the last row reached to the last one a finite cell
// can reach — the free space's reachable band, one row at a time. Exact: every coupling within
// the bound lies in the band and is evaluated as the table evaluates it. Returns the squared
// distance when it is <= bound2, +inf when it is larger (a row unreached), NaN once the cells
// evaluated exceed `budget` (then the whole table is cheaper); the cells evaluated are taken off
// `budget`. Rows and columns as in the table; `band` holds 2 (m + 1) doubles.
double squared_frechet_within(const Points& rows, const Points& columns, double bound2, double& budget,
                              std::vector<double>& band) {
  const Eigen::Index n = rows.rows(), m = columns.rows();
  band.assign(2 * static_cast<std::size_t>(m + 1), kInf);
  double* previous = band.data() + 1;  // index -1 is a +inf sentinel (j = -1)
  double* current = previous + (m + 1);
  // Row 0: (0, 0) and the horizontal run from it.
  Eigen::Index first = 0, last = -1;
  for (Eigen::Index j = 0; j < m; ++j) {
    const double squared = cell(rows, columns, 0, j);
    if (squared > bound2) break;
    current[j] = j == 0 ? squared : std::max(squared, current[j - 1]);
    last = j;
  }
  budget -= static_cast<double>(last + 2);
  if (last < 0) return kInf;
  // previous's finite cells are [previous_first, previous_last]; `current` is +inf outside
  // [first, last] and `previous` outside [first_before, last_before] (cleared before reuse).
  Eigen::Index first_before = 0, last_before = -1;
  for (Eigen::Index i = 1; i < n; ++i) {
    std::swap(previous, current);
    std::fill(current + first_before, current + last_before + 1, kInf);  // row i - 2's cells
    first_before = first;
    last_before = last;
    const Eigen::Index previous_first = first, previous_last = last;
    first = -1;
    Eigen::Index j = previous_first;
    // The cell to the left carried in a register (read back from memory it would wait on its
    // own store); a cell beyond the bound is +inf before the recurrence, off its critical path.
    double left = kInf;  // (i, previous_first - 1)
    for (; j < m; ++j) {
      // (i - 1, j), (i - 1, j - 1), (i, j - 1); beyond the last row's reach only the run along this row.
      const double above = std::min(previous[j], previous[j - 1]);
      if (j > previous_last + 1 && !(left < kInf)) break;
      const double squared = cell(rows, columns, i, j);
      const double within = squared > bound2 ? kInf : squared;
      left = std::max(within, std::min(above, left));  // +inf where no neighbour is reached
      current[j] = left;
      if (left < kInf) {
        if (first < 0) first = j;
        last = j;
      }
    }
    budget -= static_cast<double>(j - previous_first + 1);
    if (first < 0) return kInf;  // no cell of row i within the bound is reachable
    if (budget < 0.0) return kNaN;
  }
  return last == m - 1 ? current[m - 1] : kInf;
}

}  // namespace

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
  const bool a_longer = a.rows() >= b.rows();
  const Points& rows = a_longer ? a : b;
  const Points& columns = a_longer ? b : a;
  const double table_cells = static_cast<double>(rows.rows()) * static_cast<double>(columns.rows());
  // Close curves (a recovered contour against its truth) couple only near the diagonal of the
  // table: the band within a bound is a small part of it. The distance lies between a lower
  // bound (the end cells; the nearest column of each of 64 sampled rows: every row is coupled to
  // some column) and the greedy coupling's. Bounds from the lower one up by x1.25 until one
  // holds (a failed try costs little: its band dies at the first row out of reach) — while the
  // sampled rows say at most a fifth of the cells are within the bound (a band cell costs ~4
  // table cells: the recurrence along a row is sequential) and the tries have cost less than a
  // fifth of the table's cells; else the whole table (curves far apart).
  if (table_cells > kFrechetBandMinCells) {
    const Eigen::Index n = rows.rows(), m = columns.rows();
    const double greedy2 = squared_greedy_coupling(rows, columns);
    double lower2 = std::max(cell(rows, columns, 0, 0), cell(rows, columns, n - 1, m - 1));
    constexpr Eigen::Index kSampledRows = 64;
    constexpr std::size_t kSampledCells = 4096;
    const Eigen::Index stride = std::max<Eigen::Index>(1, kSampledRows * m / static_cast<Eigen::Index>(kSampledCells));
    std::vector<double> sampled;  // squared distances of a subset of the sampled rows' cells, sorted
    sampled.reserve(kSampledCells + static_cast<std::size_t>(kSampledRows));
    for (Eigen::Index k = 0; k < kSampledRows; ++k) {
      const Eigen::Index i = k * (n - 1) / (kSampledRows - 1);
      double nearest = kInf;
      for (Eigen::Index j = 0; j < m; ++j) nearest = std::min(nearest, cell(rows, columns, i, j));
      lower2 = std::max(lower2, nearest);
      for (Eigen::Index j = k % stride; j < m; j += stride) sampled.push_back(cell(rows, columns, i, j));
    }
    if (!(greedy2 > lower2)) return std::sqrt(greedy2);  // the bounds meet
    std::sort(sampled.begin(), sampled.end());
    const auto share_within = [&](double bound2) {
      return static_cast<double>(std::upper_bound(sampled.begin(), sampled.end(), bound2) - sampled.begin()) /
             static_cast<double>(sampled.size());
    };
    double budget = 0.2 * table_cells;
    std::vector<double> band;
    for (double bound2 = lower2 > 0.0 ? lower2 : 1e-4 * greedy2;; bound2 = std::min(1.5625 * bound2, greedy2)) {
      if (share_within(bound2) > 0.2) break;  // a band as costly as the table: the table
      const double squared = squared_frechet_within(rows, columns, bound2, budget, band);
      if (std::isnan(squared)) break;  // over budget: the table
      if (squared < kInf) return std::sqrt(squared);
      if (bound2 >= greedy2) break;  // cannot happen (the greedy coupling is within it); the table
    }
  }
  return std::sqrt(squared_frechet_table(rows, columns));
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
