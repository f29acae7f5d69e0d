// Signed deviation of a recovered contour along a target contour, and the intervals where
// it exceeds a tolerance.
#include <algorithm>
#include <cmath>
#include <limits>

#include "metrics/detail/polyline_check.hpp"
#include "psdtrace/error.hpp"
#include "psdtrace/metrics.hpp"
#include "psdtrace/recovery.hpp"

namespace psdtrace {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInfinity = std::numeric_limits<double>::infinity();

// Arc length where a linear piece from (s0, d0) to (s1, d1) crosses `level`.
double crossing(double s0, double d0, double s1, double d1, double level) {
  if (d1 == d0) return s0;
  return s0 + std::clamp((level - d0) / (d1 - d0), 0.0, 1.0) * (s1 - s0);
}

}  // namespace

std::vector<DeviationInterval> deviation_intervals(const Eigen::Ref<const Eigen::VectorXd>& station,
                                                   const Eigen::Ref<const Eigen::VectorXd>& deviation,
                                                   double tolerance, double merge_gap) {
  check::positive("tolerance", tolerance);
  check::non_negative("merge_gap", merge_gap);
  if (station.size() != deviation.size()) {
    throw InvalidArgument("station and deviation must have the same length (" +
                          std::to_string(station.size()) + " and " + std::to_string(deviation.size()) + ")");
  }
  if (!station.allFinite()) throw InvalidArgument("station must be finite (found NaN or inf)");
  for (Eigen::Index k = 1; k < station.size(); ++k) {
    if (!(station[k] >= station[k - 1])) throw InvalidArgument("station must be non-decreasing");
  }
  auto side = [&](Eigen::Index k) {  // +1 above +tolerance, -1 below -tolerance, 0 otherwise/NaN
    const double d = deviation[k];
    return d > tolerance ? 1 : (d < -tolerance ? -1 : 0);
  };
  std::vector<DeviationInterval> intervals;
  const Eigen::Index count = station.size();
  Eigen::Index k = 0;
  while (k < count) {
    const int sign = side(k);
    if (sign == 0) {
      ++k;
      continue;
    }
    const double level = sign * tolerance;
    const Eigen::Index first = k;
    DeviationInterval interval;
    interval.peak = deviation[k];
    interval.peak_station = station[k];
    while (k < count && side(k) == sign) {
      if (std::abs(deviation[k]) > std::abs(interval.peak)) {
        interval.peak = deviation[k];
        interval.peak_station = station[k];
      }
      ++k;
    }
    const Eigen::Index last = k - 1;
    interval.start = station[first];
    if (first > 0 && std::isfinite(deviation[first - 1])) {
      interval.start = crossing(station[first - 1], deviation[first - 1], station[first], deviation[first], level);
    }
    interval.end = station[last];
    if (last + 1 < count && std::isfinite(deviation[last + 1])) {
      interval.end = crossing(station[last], deviation[last], station[last + 1], deviation[last + 1], level);
    }
    if (!intervals.empty() && (intervals.back().peak > 0.0) == (sign > 0) &&
        interval.start - intervals.back().end < merge_gap) {
      DeviationInterval& merged = intervals.back();
      merged.end = interval.end;
      if (std::abs(interval.peak) > std::abs(merged.peak)) {
        merged.peak = interval.peak;
        merged.peak_station = interval.peak_station;
      }
    } else {
      intervals.push_back(interval);
    }
  }
  return intervals;
}

TargetDeviation deviation_along_target(const Eigen::Ref<const RowMatrixX2d>& recovered,
                                       const Eigen::Ref<const RowMatrixX2d>& target,
                                       const TargetDeviationOptions& options) {
  check::positive("station_spacing", options.station_spacing);
  check::positive("tolerance", options.tolerance);
  check::positive("max_normal_distance", options.max_normal_distance);
  check::non_negative("merge_gap", options.merge_gap);
  check::non_negative("probe_radius", options.probe_radius);
  check::non_negative("probe_min_depth", options.probe_min_depth);
  detail::check_polyline_points("target", target);
  const PolylineIndex recovered_curve(recovered, "recovered");
  detail::check_positive_length("recovered", recovered_curve.length());
  const Eigen::Index target_points = target.rows();
  Eigen::VectorXd cumulative(target_points);
  cumulative[0] = 0.0;
  for (Eigen::Index i = 1; i < target_points; ++i) {
    cumulative[i] = cumulative[i - 1] + std::hypot(target(i, 0) - target(i - 1, 0), target(i, 1) - target(i - 1, 1));
  }
  const double length = cumulative[target_points - 1];
  detail::check_positive_length("target", length);

  // Stations: the arc lengths of resample_by_spacing(target, station_spacing).
  TargetDeviation result;
  result.point = resample_by_spacing(target, options.station_spacing);
  const Eigen::Index count = result.point.rows();
  result.station.resize(count);
  for (Eigen::Index k = 0; k < count; ++k) {
    result.station[k] = length * static_cast<double>(k) / static_cast<double>(count - 1);
  }

  // Unit left normals of the segments (zero for zero-length ones); the free-space side.
  const double orientation = free_side_orientation(target, options.material_side);
  RowMatrixX2d segment_normal(target_points - 1, 2);
  for (Eigen::Index i = 0; i + 1 < target_points; ++i) {
    const double ty = target(i + 1, 0) - target(i, 0), tz = target(i + 1, 1) - target(i, 1);
    const double norm = std::hypot(ty, tz);
    segment_normal(i, 0) = norm > 0.0 ? -orientation * tz / norm : 0.0;
    segment_normal(i, 1) = norm > 0.0 ? orientation * ty / norm : 0.0;
  }

  result.normal.resize(count, 2);
  result.deviation.resize(count);
  const double vertex_tolerance = 1e-12 * length;
  const double* begin = cumulative.data();
  for (Eigen::Index k = 0; k < count; ++k) {
    const double s = result.station[k];
    Eigen::Index i = std::upper_bound(begin, begin + target_points, s) - begin - 1;
    i = std::clamp<Eigen::Index>(i, 0, target_points - 2);
    while (i > 0 && !(cumulative[i + 1] > cumulative[i])) --i;     // a segment of positive length
    while (i + 2 < target_points && !(cumulative[i + 1] > cumulative[i])) ++i;
    double ny = segment_normal(i, 0), nz = segment_normal(i, 1);
    if (i > 0 && std::abs(s - cumulative[i]) <= vertex_tolerance) {  // at a vertex: bisector
      Eigen::Index previous = i - 1;
      while (previous > 0 && !(cumulative[previous + 1] > cumulative[previous])) --previous;
      const double by = ny + segment_normal(previous, 0), bz = nz + segment_normal(previous, 1);
      const double norm = std::hypot(by, bz);
      if (norm > 1e-9) {
        ny = by / norm;
        nz = bz / norm;
      }
    }
    result.normal(k, 0) = ny;
    result.normal(k, 1) = nz;
    const double qy = result.point(k, 0), qz = result.point(k, 1);
    const double outward = recovered_curve.first_crossing(qy, qz, ny, nz, options.max_normal_distance);
    const double inward = recovered_curve.first_crossing(qy, qz, -ny, -nz, options.max_normal_distance);
    if (outward == kInfinity && inward == kInfinity) {
      result.deviation[k] = kNaN;
    } else {
      result.deviation[k] = outward <= inward ? outward : -inward;
    }
  }
  const std::vector<DeviationInterval> intervals =
      deviation_intervals(result.station, result.deviation, options.tolerance, options.merge_gap);
  if (options.probe_radius > 0.0) {
    ProbeReachOptions reach_options;
    reach_options.material_side = options.material_side;
    reach_options.min_depth = options.probe_min_depth;
    result.unreachable = probe_reachable(target, options.probe_radius, reach_options).unreachable;
  }
  auto unreachable_at = [&](double s) {
    for (const UnreachableStretch& stretch : result.unreachable) {
      if (s >= stretch.start && s <= stretch.end) return true;
    }
    return false;
  };
  // Split each interval where it enters or leaves an unreachable stretch.
  for (const DeviationInterval& interval : intervals) {
    std::vector<double> cuts{interval.start};
    for (const UnreachableStretch& stretch : result.unreachable) {
      for (double edge : {stretch.start, stretch.end}) {
        if (edge > interval.start && edge < interval.end) cuts.push_back(edge);
      }
    }
    cuts.push_back(interval.end);
    std::sort(cuts.begin(), cuts.end());
    for (std::size_t c = 0; c + 1 < cuts.size(); ++c) {
      DeviationInterval piece = interval;
      piece.start = cuts[c];
      piece.end = cuts[c + 1];
      if (cuts.size() > 2) {
        if (!(piece.end > piece.start)) continue;
        piece.peak = 0.0;
        piece.peak_station = 0.5 * (piece.start + piece.end);
        for (Eigen::Index k = 0; k < count; ++k) {
          const double s = result.station[k];
          if (s >= piece.start && s <= piece.end && std::isfinite(result.deviation[k]) &&
              std::abs(result.deviation[k]) > std::abs(piece.peak)) {
            piece.peak = result.deviation[k];
            piece.peak_station = s;
          }
        }
        if (piece.peak == 0.0) piece.peak = interval.peak;  // no station inside: keep the sign
      }
      piece.reachable = !unreachable_at(0.5 * (piece.start + piece.end));
      result.intervals.push_back(piece);
    }
  }
  if (!result.intervals.empty()) {
    Eigen::VectorXd ends(2 * static_cast<Eigen::Index>(result.intervals.size()));
    for (std::size_t j = 0; j < result.intervals.size(); ++j) {
      ends[2 * static_cast<Eigen::Index>(j)] = result.intervals[j].start;
      ends[2 * static_cast<Eigen::Index>(j) + 1] = result.intervals[j].end;
    }
    RowMatrixX2d where(ends.size(), 2);
    points_at_arc_length(target, cumulative, ends, where);
    for (std::size_t j = 0; j < result.intervals.size(); ++j) {
      DeviationInterval& interval = result.intervals[j];
      interval.start_y = where(2 * static_cast<Eigen::Index>(j), 0);
      interval.start_z = where(2 * static_cast<Eigen::Index>(j), 1);
      interval.end_y = where(2 * static_cast<Eigen::Index>(j) + 1, 0);
      interval.end_z = where(2 * static_cast<Eigen::Index>(j) + 1, 1);
    }
  }
  return result;
}

}  // namespace psdtrace
