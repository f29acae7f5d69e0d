#include <algorithm>
#include <cmath>
#include <string>

#include "psdtrace/error.hpp"
#include "psdtrace/recovery.hpp"

namespace psdtrace {

namespace {

void check_polyline(const char* field, const Eigen::Ref<const RowMatrixX2d>& points) {
  if (points.rows() < 2) {
    throw InvalidArgument(std::string(field) + " must have at least 2 points (got " +
                          std::to_string(points.rows()) + ")");
  }
  if (!points.allFinite()) throw InvalidArgument(std::string(field) + " must be finite (found NaN or inf)");
}

}  // namespace

Eigen::VectorXd arc_length(const Eigen::Ref<const RowMatrixX2d>& points) {
  check_polyline("points", points);
  Eigen::VectorXd cumulative(points.rows());
  cumulative[0] = 0.0;
  for (Eigen::Index i = 1; i < points.rows(); ++i) {
    cumulative[i] = cumulative[i - 1] + std::hypot(points(i, 0) - points(i - 1, 0),
                                                   points(i, 1) - points(i - 1, 1));
  }
  return cumulative;
}

void points_at_arc_length(const Eigen::Ref<const RowMatrixX2d>& points,
                          const Eigen::Ref<const Eigen::VectorXd>& cumulative,
                          const Eigen::Ref<const Eigen::VectorXd>& stations,
                          Eigen::Ref<RowMatrixX2d> out) noexcept {
  const Eigen::Index last = points.rows() - 1;
  const double total = cumulative[last];
  const double* begin = cumulative.data();
  const double* end = begin + cumulative.size();
  for (Eigen::Index k = 0; k < stations.size(); ++k) {
    const double s = std::clamp(stations[k], 0.0, total);
    // Segment i -> i+1 with cumulative[i] <= s <= cumulative[i+1] and positive length.
    Eigen::Index i = std::upper_bound(begin, end, s) - begin - 1;
    i = std::clamp<Eigen::Index>(i, 0, last - 1);
    while (i > 0 && cumulative[i + 1] <= cumulative[i]) --i;  // s at the end of a run of repeats
    const double length = cumulative[i + 1] - cumulative[i];
    const double t = length > 0.0 ? std::clamp((s - cumulative[i]) / length, 0.0, 1.0) : 0.0;
    out(k, 0) = points(i, 0) + t * (points(i + 1, 0) - points(i, 0));
    out(k, 1) = points(i, 1) + t * (points(i + 1, 1) - points(i, 1));
  }
}

RowMatrixX2d resample_by_count(const Eigen::Ref<const RowMatrixX2d>& points, Eigen::Index count) {
  check_polyline("points", points);
  check::at_least("count", count, 2);
  const Eigen::VectorXd cumulative = arc_length(points);
  const double total = cumulative[points.rows() - 1];
  if (!(total > 0.0)) throw InvalidArgument("points must have a positive length (all points coincide)");
  Eigen::VectorXd stations(count);
  for (Eigen::Index k = 0; k < count; ++k) {
    stations[k] = total * static_cast<double>(k) / static_cast<double>(count - 1);
  }
  RowMatrixX2d out(count, 2);
  points_at_arc_length(points, cumulative, stations, out);
  out.row(0) = points.row(0);
  out.row(count - 1) = points.row(points.rows() - 1);
  return out;
}

RowMatrixX2d resample_by_spacing(const Eigen::Ref<const RowMatrixX2d>& points, double spacing) {
  check_polyline("points", points);
  check::positive("spacing", spacing);
  const Eigen::VectorXd cumulative = arc_length(points);
  const double total = cumulative[points.rows() - 1];
  if (!(total > 0.0)) throw InvalidArgument("points must have a positive length (all points coincide)");
  const double intervals = total / spacing;
  if (intervals > 1.0e8) {
    throw InvalidArgument("spacing must give at most 1e8 points (got " + std::to_string(spacing) +
                          " m for a length of " + std::to_string(total) + " m)");
  }
  const double rounded = std::round(intervals);
  const double count_intervals =
      std::abs(intervals - rounded) <= 1e-9 * std::max(1.0, intervals) ? rounded : std::ceil(intervals);
  return resample_by_count(points, static_cast<Eigen::Index>(std::max(1.0, count_intervals)) + 1);
}

}  // namespace psdtrace
