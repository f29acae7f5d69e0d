// What a disc probe can touch of a contour: the boundary of the morphological opening of the
// free space by the disc, and the stretches of the contour it cannot reach.
//
// The centre of a disc touching the contour at a point p lies on p + r n, n the free-side
// normal; at a convex vertex (seen from the free space) n sweeps a fan between the normals of
// the two segments. This "centre path" is walked in pieces (one per segment, one per convex
// fan); a centre is admissible when its distance to the whole contour is >= r (the disc does not
// penetrate). Contour points whose centre is admissible are touched; the others form the
// unreachable stretches. Their ends are found by bisection on the piece, and each stretch is
// replaced by the arcs of the two discs at its ends, joined where the two circles cross on the
// material side (one arc when both discs are the same, as in a concave corner).
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "common/detail/constants.hpp"
#include "metrics/detail/polyline_check.hpp"
#include "psdtrace/error.hpp"
#include "psdtrace/metrics.hpp"

namespace psdtrace {

namespace {

using detail::kPi;

struct Vec {
  double y = 0.0, z = 0.0;
};

Vec operator+(Vec a, Vec b) { return {a.y + b.y, a.z + b.z}; }
Vec operator-(Vec a, Vec b) { return {a.y - b.y, a.z - b.z}; }
Vec operator*(double k, Vec a) { return {k * a.y, k * a.z}; }
double norm(Vec a) { return std::hypot(a.y, a.z); }

// One piece of the centre path: a segment (contour point moves, normal fixed) or a fan at a
// convex vertex (contour point fixed, normal turns from angle0 by sweep).
struct Piece {
  bool fan = false;
  Vec from, to;           // contour points at u = 0 and u = 1 (equal for a fan)
  Vec normal;             // segment: the free-side normal
  double angle0 = 0.0;    // fan: angle of the normal at u = 0
  double sweep = 0.0;     // fan: signed turn of the normal from u = 0 to u = 1
  double s0 = 0.0, s1 = 0.0;  // arc length of the contour point at u = 0 and u = 1
};

Vec contour_point(const Piece& piece, double u) {
  return piece.fan ? piece.from : piece.from + u * (piece.to - piece.from);
}

Vec normal_at(const Piece& piece, double u) {
  if (!piece.fan) return piece.normal;
  const double angle = piece.angle0 + u * piece.sweep;
  return {std::cos(angle), std::sin(angle)};
}

double arc_at(const Piece& piece, double u) { return piece.s0 + u * (piece.s1 - piece.s0); }

// A station on the centre path: piece index and position u in [0, 1].
struct Station {
  std::size_t piece = 0;
  double u = 0.0;
};

// Where a stretch of touched points ends or begins: the contour point, the disc centre there.
struct Touch {
  Vec point, centre;
  double s = 0.0;
};

}  // namespace

double free_side_orientation(const Eigen::Ref<const RowMatrixX2d>& polyline, MaterialSide side) noexcept {
  const bool towards_plus_y = polyline.rows() < 1 || polyline(polyline.rows() - 1, 0) >= polyline(0, 0);
  switch (side) {
    case MaterialSide::below: return towards_plus_y ? 1.0 : -1.0;
    case MaterialSide::above: return towards_plus_y ? -1.0 : 1.0;
    case MaterialSide::right: return 1.0;
    case MaterialSide::left: return -1.0;
  }
  return 1.0;
}

ProbeReach probe_reachable(const Eigen::Ref<const RowMatrixX2d>& contour, double probe_radius,
                           const ProbeReachOptions& options) {
  detail::check_polyline_points("contour", contour);
  check::non_negative("probe_radius", probe_radius);
  check::non_negative("min_depth", options.min_depth);
  check::in_closed("arc_step", options.arc_step, 1e-6, kPi / 4.0);
  check::in_closed("sample_fraction", options.sample_fraction, 1e-6, 1.0);
  const PolylineIndex index(contour, "contour");
  detail::check_positive_length("contour", index.length());

  ProbeReach result;
  result.probe_radius = probe_radius;
  if (probe_radius == 0.0) {
    result.curve = contour;
    return result;
  }
  const double r = probe_radius;
  const double orientation = free_side_orientation(contour, options.material_side);
  const Eigen::VectorXd& cumulative = index.cumulative_length();

  // Pieces of the centre path, over the segments of positive length.
  std::vector<Piece> pieces;
  Vec previous_direction{0.0, 0.0};
  bool have_previous = false;
  for (Eigen::Index i = 0; i + 1 < contour.rows(); ++i) {
    const Vec a{contour(i, 0), contour(i, 1)}, b{contour(i + 1, 0), contour(i + 1, 1)};
    const double length = norm(b - a);
    if (!(length > 0.0)) continue;
    const Vec direction = (1.0 / length) * (b - a);
    const Vec normal{-orientation * direction.z, orientation * direction.y};  // free side
    if (have_previous) {
      const double cross = previous_direction.y * direction.z - previous_direction.z * direction.y;
      const double dot = previous_direction.y * direction.y + previous_direction.z * direction.z;
      const double turn = std::atan2(std::abs(cross), dot);  // in [0, pi]
      // Convex seen from the free space: the contour turns away from it (or folds back).
      const bool convex = orientation * cross < 0.0 || (cross == 0.0 && dot < 0.0);
      if (convex && turn > 0.0) {
        Piece fan;
        fan.fan = true;
        fan.from = fan.to = a;
        const Vec previous_normal{-orientation * previous_direction.z, orientation * previous_direction.y};
        fan.angle0 = std::atan2(previous_normal.z, previous_normal.y);
        fan.sweep = -orientation * turn;
        fan.s0 = fan.s1 = cumulative[i];
        pieces.push_back(fan);
      }
    }
    Piece segment;
    segment.from = a;
    segment.to = b;
    segment.normal = normal;
    segment.s0 = cumulative[i];
    segment.s1 = cumulative[i + 1];
    pieces.push_back(segment);
    previous_direction = direction;
    have_previous = true;
  }

  const double slack = 1e-9 * r;
  auto admissible = [&](const Station& station) {
    const Piece& piece = pieces[station.piece];
    const Vec centre = contour_point(piece, station.u) + r * normal_at(piece, station.u);
    return index.closest(centre.y, centre.z).distance >= r - slack;
  };
  auto touch_at = [&](const Station& station) {
    const Piece& piece = pieces[station.piece];
    const Vec point = contour_point(piece, station.u);
    return Touch{point, point + r * normal_at(piece, station.u), arc_at(piece, station.u)};
  };

  // Where the disc touching segment p can first and last touch it, as far as the neighbouring
  // segments allow: at a concave vertex turning by theta the disc touches both segments
  // r tan(theta / 2) from the vertex. (Samples alone would miss a short segment's admissible
  // middle on a finely sampled concave curve.)
  auto concave_offset = [&](std::size_t segment, int side) -> double {
    // side -1: the vertex at the start of `segment`, +1: at its end; 0 when convex or an end.
    const std::size_t other = side < 0 ? segment - 1 : segment + 1;
    if ((side < 0 && segment == 0) || other >= pieces.size() || pieces[other].fan) return 0.0;
    const Piece& a = side < 0 ? pieces[other] : pieces[segment];
    const Piece& b = side < 0 ? pieces[segment] : pieces[other];
    const Vec ta = a.to - a.from, tb = b.to - b.from;
    const double cross = ta.y * tb.z - ta.z * tb.y, dot = ta.y * tb.y + ta.z * tb.z;
    const double turn = std::atan2(std::abs(cross), dot);
    if (!(orientation * cross > 0.0) || turn >= kPi - 1e-12) return 0.0;
    return r * std::tan(0.5 * turn);
  };

  // Stations along every piece: segments every sample_fraction * r (at least 2 parts) plus the
  // touching limits above, fans every arc_step / 2.
  std::vector<Station> stations;
  const double spacing = options.sample_fraction * r;
  std::vector<double> at;
  for (std::size_t p = 0; p < pieces.size(); ++p) {
    const Piece& piece = pieces[p];
    const double extent = piece.fan ? std::abs(piece.sweep) / (0.5 * options.arc_step) : (piece.s1 - piece.s0) / spacing;
    const long long parts = std::max(piece.fan ? 1LL : 2LL, static_cast<long long>(std::ceil(extent)));
    if (static_cast<double>(stations.size()) + static_cast<double>(parts) > 5.0e7) {
      check::fail("probe_radius", "large enough for <= 5e7 samples of the contour", probe_radius);
    }
    at.clear();
    for (long long k = 0; k <= parts; ++k) at.push_back(static_cast<double>(k) / static_cast<double>(parts));
    if (!piece.fan) {
      const double length = piece.s1 - piece.s0;
      const double lo = concave_offset(p, -1) / length, hi = 1.0 - concave_offset(p, +1) / length;
      const double nudge = 1e-9;
      if (lo > 0.0 && lo + nudge < 1.0) at.push_back(lo + nudge);
      if (hi < 1.0 && hi - nudge > 0.0) at.push_back(hi - nudge);
      std::sort(at.begin(), at.end());
    }
    for (double u : at) stations.push_back({p, u});
  }
  std::vector<char> ok(stations.size());
  bool any = false;
  for (std::size_t k = 0; k < stations.size(); ++k) {
    ok[k] = admissible(stations[k]) ? 1 : 0;
    any = any || ok[k];
  }
  if (!any) {
    check::fail("probe_radius", "small enough that the probe touches the contour somewhere", probe_radius);
  }

  // The boundary between admissible station a and inadmissible station b (adjacent): bisection
  // on the piece when both are on the same one, else the admissible one itself.
  auto boundary = [&](std::size_t good, std::size_t bad) {
    Station lo = stations[good], hi = stations[bad];
    if (lo.piece != hi.piece) return touch_at(lo);
    for (int iteration = 0; iteration < 50; ++iteration) {
      const Station mid{lo.piece, 0.5 * (lo.u + hi.u)};
      (admissible(mid) ? lo : hi) = mid;
    }
    return touch_at(lo);
  };

  auto emit = [&](std::vector<Vec>& curve, Vec point) {
    if (curve.empty() || norm(point - curve.back()) > 1e-12 * r) curve.push_back(point);
  };
  // Arc of the circle (centre, r) from `from` to `to`, turning with the free side outside.
  auto emit_arc = [&](std::vector<Vec>& curve, Vec centre, Vec from, Vec to) {
    const double a0 = std::atan2(from.z - centre.z, from.y - centre.y);
    const double a1 = std::atan2(to.z - centre.z, to.y - centre.y);
    double sweep = a1 - a0;
    // Around a concave place the contact point turns like the contour: +orientation.
    if (orientation > 0.0) {
      while (sweep < 0.0) sweep += 2.0 * kPi;
    } else {
      while (sweep > 0.0) sweep -= 2.0 * kPi;
    }
    // A fillet arc is shorter than a half turn plus a little; a near full turn is an end point
    // found a rounding error behind the start: the tiny arc the other way.
    if (sweep > 1.5 * kPi) sweep -= 2.0 * kPi;
    if (sweep < -1.5 * kPi) sweep += 2.0 * kPi;
    const long long parts = std::max(1LL, static_cast<long long>(std::ceil(std::abs(sweep) / options.arc_step)));
    for (long long k = 1; k < parts; ++k) {
      const double angle = a0 + sweep * static_cast<double>(k) / static_cast<double>(parts);
      emit(curve, Vec{centre.y + r * std::cos(angle), centre.z + r * std::sin(angle)});
    }
    emit(curve, to);
  };

  std::vector<Vec> curve;
  struct Pending {
    UnreachableStretch stretch;
    std::size_t first, last;  // its inadmissible stations
  };
  std::vector<Pending> pending;
  const std::size_t count = stations.size();
  std::size_t k = 0;
  while (k < count) {
    if (ok[k]) {
      const Station& station = stations[k];
      const Piece& piece = pieces[station.piece];
      if (!piece.fan) emit(curve, contour_point(piece, station.u));
      else emit(curve, piece.from);
      ++k;
      continue;
    }
    // An inadmissible run [first, last].
    const std::size_t first = k;
    while (k < count && !ok[k]) ++k;
    const std::size_t last = k - 1;
    const bool from_start = first == 0, to_end = k == count;
    Touch begin, finish;
    if (!from_start) begin = boundary(first - 1, first);
    if (!to_end) finish = boundary(k, last);
    UnreachableStretch stretch;
    stretch.start = from_start ? 0.0 : begin.s;
    stretch.end = to_end ? index.length() : finish.s;
    const Vec start_point = from_start ? touch_at(stations[0]).point : begin.point;
    const Vec end_point = to_end ? touch_at(stations[count - 1]).point : finish.point;
    stretch.start_y = start_point.y;
    stretch.start_z = start_point.z;
    stretch.end_y = end_point.y;
    stretch.end_z = end_point.z;
    if (stretch.end > stretch.start) pending.push_back({stretch, first, last});

    if (from_start || to_end) continue;  // the disc hangs beyond the contour: nothing to draw
    emit(curve, begin.point);
    const Vec between = finish.centre - begin.centre;
    const double distance = norm(between);
    if (distance <= 1e-6 * r) {  // one disc touching both sides (a concave corner): one arc
      emit_arc(curve, 0.5 * (begin.centre + finish.centre), begin.point, finish.point);
    } else if (distance < 2.0 * r) {
      const Vec middle = 0.5 * (begin.centre + finish.centre);
      const double half = std::sqrt(r * r - 0.25 * distance * distance);
      const Vec left{-between.z / distance, between.y / distance};
      // Of the two crossings of the circles, the one on the material side: nearer the contour.
      const Vec one = middle + half * left, other = middle + (-half) * left;
      const Vec crossing = index.closest(one.y, one.z).distance <= index.closest(other.y, other.z).distance ? one : other;
      emit_arc(curve, begin.centre, begin.point, crossing);
      emit_arc(curve, finish.centre, crossing, finish.point);
    } else {
      emit(curve, finish.point);  // a pocket behind a neck narrower than the disc: the chord
    }
    emit(curve, finish.point);
  }

  result.curve.resize(static_cast<Eigen::Index>(curve.size()), 2);
  for (std::size_t j = 0; j < curve.size(); ++j) {
    result.curve(static_cast<Eigen::Index>(j), 0) = curve[j].y;
    result.curve(static_cast<Eigen::Index>(j), 1) = curve[j].z;
  }
  if (result.curve.rows() < 2) {
    check::fail("probe_radius", "small enough that the probe touches more than one point of the contour", probe_radius);
  }
  // Depth of each stretch: the largest distance from its contour points (stations and
  // vertices) to the reachable curve, i.e. to the opened free space.
  const PolylineIndex reachable(result.curve, "reachable curve");
  for (Pending& item : pending) {
    UnreachableStretch& stretch = item.stretch;
    double depth = 0.0;
    for (std::size_t j = item.first; j <= item.last; ++j) {
      const Vec point = touch_at(stations[j]).point;
      depth = std::max(depth, reachable.closest(point.y, point.z).distance);
    }
    // Densely along the stretch too: the gap can peak inside a segment (a flat slot bottom).
    const double step = r / 256.0;
    const long long samples = std::min(2000000LL, static_cast<long long>(std::ceil((stretch.end - stretch.start) / step)));
    Eigen::Index segment = 0;
    for (long long k = 0; k <= samples; ++k) {
      const double s = stretch.start + (stretch.end - stretch.start) * static_cast<double>(k) / static_cast<double>(std::max(1LL, samples));
      while (segment + 2 < contour.rows() && cumulative[segment + 1] < s) ++segment;
      const double piece = cumulative[segment + 1] - cumulative[segment];
      const double t = piece > 0.0 ? std::clamp((s - cumulative[segment]) / piece, 0.0, 1.0) : 0.0;
      const double y = contour(segment, 0) + t * (contour(segment + 1, 0) - contour(segment, 0));
      const double z = contour(segment, 1) + t * (contour(segment + 1, 1) - contour(segment, 1));
      depth = std::max(depth, reachable.closest(y, z).distance);
    }
    for (Eigen::Index v = 0; v < contour.rows(); ++v) {
      if (cumulative[v] > stretch.start && cumulative[v] < stretch.end) {
        depth = std::max(depth, reachable.closest(contour(v, 0), contour(v, 1)).distance);
      }
    }
    stretch.depth = depth;
    if (!(depth < options.min_depth)) result.unreachable.push_back(stretch);
  }
  return result;
}

RowMatrixX2d cut_to_span(const Eigen::Ref<const RowMatrixX2d>& polyline, double start, double end) {
  detail::check_polyline_points("polyline", polyline);
  check::finite("start", start);
  check::finite("end", end);
  const PolylineIndex index(polyline, "polyline");
  const Eigen::VectorXd& cumulative = index.cumulative_length();
  const double length = index.length();
  start = std::clamp(start, 0.0, length);
  end = std::clamp(end, 0.0, length);
  if (!(end > start)) {
    throw InvalidArgument("the span to cut must have start < end along the polyline (got " + std::to_string(start) +
                          " to " + std::to_string(end) + " m of " + std::to_string(length) + " m)");
  }
  auto point_at = [&](double s) {
    Eigen::Index i = std::upper_bound(cumulative.data(), cumulative.data() + cumulative.size(), s) - cumulative.data() - 1;
    i = std::clamp<Eigen::Index>(i, 0, polyline.rows() - 2);
    const double piece = cumulative[i + 1] - cumulative[i];
    const double t = piece > 0.0 ? std::clamp((s - cumulative[i]) / piece, 0.0, 1.0) : 0.0;
    return Eigen::RowVector2d(polyline.row(i) + t * (polyline.row(i + 1) - polyline.row(i)));
  };
  std::vector<Eigen::Index> inside;
  for (Eigen::Index i = 0; i < polyline.rows(); ++i) {
    if (cumulative[i] > start && cumulative[i] < end) inside.push_back(i);
  }
  RowMatrixX2d out(static_cast<Eigen::Index>(inside.size()) + 2, 2);
  out.row(0) = point_at(start);
  for (std::size_t j = 0; j < inside.size(); ++j) out.row(static_cast<Eigen::Index>(j) + 1) = polyline.row(inside[j]);
  out.row(out.rows() - 1) = point_at(end);
  return out;
}

Eigen::Vector2d covered_span(const PolylineIndex& curve, const Eigen::Ref<const RowMatrixX2d>& points) {
  if (points.rows() < 1) throw InvalidArgument("traced must have at least 1 point (got 0)");
  if (!points.allFinite()) throw InvalidArgument("traced must be finite (found NaN or inf)");
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const double s = curve.arc_length_at(curve.closest(points(i, 0), points(i, 1)));
    lo = std::min(lo, s);
    hi = std::max(hi, s);
  }
  return {lo, hi};
}

}  // namespace psdtrace
