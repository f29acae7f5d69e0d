#pragma once
//! The world: a contour in the robot's YZ plane (robot frame: y horizontal, z up).
//!
//! A contour is an open polyline through points (y, z) [m]. The object's material is BELOW
//! the curve, free space above: the outward normal is the side that points up for a curve
//! that is a height profile. Precisely, with sigma = sign(last.y - first.y), the outward
//! normal of a segment of unit direction t = (ty, tz) is sigma * (-tz, ty); the tangent
//! reported by the queries is the direction of increasing arc length (first point -> last).
//! Built-in contours run from y = +0.11 m to y = -0.11 m (the paper's runs go from
//! y = +0.1 m to y = -0.1 m), have mean height z = 0 over their span and stay inside
//! y in [-0.12, 0.12] m, z in [-0.05, 0.05] m.
//!
//! Queries are noexcept and never allocate; the uniform grid of PolylineIndex
//! (psdtrace/polyline_index.hpp, the metrics' index too; built once in the constructor) makes
//! them cost O(segments near the point), not O(all segments).

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "psdtrace/polyline_index.hpp"
#include "psdtrace/types.hpp"

namespace psdtrace {

//! Result of a closest-point query.
struct ContourQuery {
  Eigen::Vector2d closest_point{0.0, 0.0};  //!< closest point of the contour (y, z) [m]
  //! Outward unit normal at the closest point (towards free space). On a segment: the
  //! segment's normal; at a vertex (a corner or an end): along the line from the vertex
  //! to the query point, pointing outwards.
  Eigen::Vector2d normal{0.0, 1.0};
  Eigen::Vector2d tangent{1.0, 0.0};  //!< unit tangent, direction of increasing arc length
  double signed_distance = 0.0;       //!< [m], > 0 in free space (above), < 0 in the material
  double arc_length = 0.0;            //!< arc length from the first point to closest_point [m]
  std::int64_t segment = -1;          //!< segment holding the closest point (-1: none found)
  bool at_vertex = false;             //!< the closest point is a vertex (corner or end)
};

//! Built-in sinusoid (paper Fig. 4(a)): z = amplitude * sin(2 pi y / period), sampled with
//! `segments` straight segments from y_max down to y_min. Defaults: 1.5 periods over the
//! paper's 0.2 m run, 0.02 m amplitude (peak slope 43 deg, smallest radius of curvature
//! 22.5 mm, so a tool disc of radius < 22 mm touches the valleys at one point).
//! The mean height over a span symmetric about y = 0 is exactly 0. The default 400 segments
//! are 0.55 mm long: their chords stray at most L^2 / (8 R) = 1.7 um from the curve.
struct SinusoidContourOptions {
  double amplitude = 0.02;         //!< [m] (>= 0, <= 0.05)
  double period = 0.2 / 1.5;       //!< [m] (> 0)
  double y_min = -0.11;            //!< start of the span [m] (>= -0.12)
  double y_max = 0.11;             //!< end of the span [m] (<= 0.12, > y_min)
  int segments = 400;              //!< polyline segments (>= 8): 0.55 mm long, chord error < 1.7 um
};

//! Built-in 90 degree step (paper Fig. 4(b)): a flat floor with a raised block of
//! `height` and `block_width`, centred at block_centre, with two vertical walls and sharp
//! corners; runs from y_max down to y_min. The floor height is chosen so that the mean
//! height over [y_min, y_max] is 0: floor = -height * block_width / (y_max - y_min).
//! Defaults: 0.03 m high, 0.08 m wide block in the middle of the 0.22 m span (floor
//! -10.9 mm, top +19.1 mm). Exact polyline (5 segments): the corners are exact.
struct Step90ContourOptions {
  double height = 0.03;            //!< wall height [m] (> 0, <= 0.08)
  double block_width = 0.08;       //!< width of the raised block [m] (> 0)
  double block_centre = 0.0;       //!< y of the block's centre [m]
  double y_min = -0.11;            //!< start of the span [m] (>= -0.12)
  double y_max = 0.11;             //!< end of the span [m] (<= 0.12, > y_min)
};

//! Caller-owned state of Contour::touching's candidate cache (see there); no allocation.
struct TouchCache {
  static constexpr std::size_t capacity = 64;  //!< most segments a cache holds
  Eigen::Vector2d centre{0.0, 0.0};            //!< where the candidates were gathered [m]
  double radius = -1.0;                        //!< the disc radius they were gathered for [m]
  double margin = 0.0;                         //!< how far the disc may move before a new gathering [m]
  std::size_t count = 0;                       //!< candidates in `segments`
  bool valid = false;                          //!< false: gather at the next query
  //! Every segment within radius + margin of centre, nearest first (by `clearance`).
  std::array<std::int32_t, capacity> segments{};
  //! Each one's distance from `centre` minus radius (minus 1e-9 radius for rounding) [m],
  //! ascending: a query at p examines only those with clearance <= |p - centre| (the others
  //! lie farther than radius from p).
  std::array<double, capacity> clearance{};
  std::uint64_t gathered = 0;                  //!< number of gatherings (for tests and profiles)
};

class Contour {
 public:
  //! A vertex whose segments turn by more than this is a corner [rad] (20 deg).
  static constexpr double kSharpCornerAngle = 0.3490658503988659;

  //! From points (N, 2) = (y, z) [m] in path order. Throws InvalidArgument when N < 2, a
  //! point is not finite, two consecutive points coincide (naming the index), or the first
  //! and last points have the same y (the free side would be undefined).
  explicit Contour(const Eigen::Ref<const RowMatrixX2d>& points);

  static Contour sinusoid(const SinusoidContourOptions& options = SinusoidContourOptions());
  static Contour step90(const Step90ContourOptions& options = Step90ContourOptions());

  //! Closest point, outward normal, tangent, signed distance and arc length for point p.
  ContourQuery closest(const Eigen::Vector2d& p) const noexcept;

  //! As closest(), but gives up (returns false, `out` untouched) when no point of the
  //! contour is within max_distance of p: cheap for points far from the contour.
  bool closest_within(const Eigen::Vector2d& p, double max_distance, ContourQuery& out) const noexcept;

  double signed_distance(const Eigen::Vector2d& p) const noexcept { return closest(p).signed_distance; }
  Eigen::Vector2d normal(const Eigen::Vector2d& p) const noexcept { return closest(p).normal; }
  Eigen::Vector2d tangent(const Eigen::Vector2d& p) const noexcept { return closest(p).tangent; }
  double arc_length(const Eigen::Vector2d& p) const noexcept { return closest(p).arc_length; }

  //! Every separate local minimum of the distance from p to the contour that lies closer
  //! than `radius` (the places a disc of that radius centred at p touches the contour: one
  //! on a smooth stretch, two in a concave corner, a vertex at a convex corner). Minima of
  //! one patch (joined along the contour by vertices inside the disc, none of them turning
  //! by more than kSharpCornerAngle) count once, at the closest: the ripples of a polyline
  //! sampling a concave curve are not separate contacts. Writes at
  //! most `capacity` of them (the deepest first when there are more) and returns how many.
  //! When p is inside the material (a negative signed distance) only the closest point is
  //! returned: the disc is through the surface and that point is the way out.
  std::size_t touching(const Eigen::Vector2d& p, double radius, ContourQuery* out,
                       std::size_t capacity) const noexcept;
  //! The same result, for a disc that moves little between queries (the simulated tool: well
  //! under a micrometre per physics substep): the segments within radius + margin of the
  //! cache's centre (margin = radius / 20) are gathered once, and while p stays within margin
  //! of that centre only they are examined; any segment within radius of p is among them.
  //! Of those, only the ones whose distance from the centre is at most radius + |p - centre|
  //! can be within radius of p (triangle inequality): they are kept nearest first and the
  //! examination stops at the first that cannot.
  //! Falls back to the plain query when more than TouchCache::capacity segments are near.
  std::size_t touching(const Eigen::Vector2d& p, double radius, ContourQuery* out, std::size_t capacity,
                       TouchCache& cache) const noexcept;

  //! The point at arc length s [m] (clamped to [0, length()]).
  Eigen::Vector2d point_at(double s) const noexcept;

  //! Batch closest-point queries over (N, 2) points; every output has N rows.
  void closest_batch(const Eigen::Ref<const RowMatrixX2d>& points, Eigen::Ref<RowMatrixX2d> closest_points,
                     Eigen::Ref<RowMatrixX2d> normals, Eigen::Ref<RowMatrixX2d> tangents,
                     Eigen::Ref<Eigen::VectorXd> signed_distances,
                     Eigen::Ref<Eigen::VectorXd> arc_lengths) const;

  //! The polyline's points (y, z) [m].
  const std::vector<Eigen::Vector2d>& points() const noexcept { return points_; }
  //! The points as a row-major (N, 2) array (caller-owned, N = point_count()).
  void copy_points(Eigen::Ref<RowMatrixX2d> out) const;
  std::size_t point_count() const noexcept { return points_.size(); }
  std::size_t segment_count() const noexcept { return lengths_.size(); }
  double length() const noexcept { return cumulative_.back(); }
  //! +1 when the contour runs towards +y, -1 towards -y (see the file comment).
  int direction() const noexcept { return sigma_ > 0 ? 1 : -1; }

 private:
  struct Candidate {
    std::int64_t segment;
    double along;       // distance from the segment start to the foot [m], clamped
    double distance2;   // squared distance [m^2]
  };
  Candidate nearest_on_segment(std::int64_t segment, const Eigen::Vector2d& p) const noexcept;
  ContourQuery make_query(const Candidate& best, const Eigen::Vector2d& p) const noexcept;

  // std::vector, not an Eigen dynamic matrix: the core is compiled with -march=native and
  // its callers may not be, and Eigen's aligned heap differs between the two.
  std::vector<Eigen::Vector2d> points_;
  std::vector<Eigen::Vector2d> directions_;  // unit direction of each segment
  std::vector<Eigen::Vector2d> normals_;     // outward unit normal of each segment
  std::vector<Eigen::Vector2d> vertex_normals_;  // pseudo-normal of each vertex
  std::vector<std::uint8_t> vertex_sharp_;   // 1 where the polyline turns by > kSharpCornerAngle
  std::vector<double> lengths_;              // segment lengths
  std::vector<double> cumulative_;           // arc length at each vertex
  double sigma_ = 1.0;

  PolylineIndex index_;  // the grid over the segments
  // touching()'s examination of one segment (candidate within radius): a local minimum is
  // appended to minima (at most kTouchBuffer), `inside` set when p is in the material.
  static constexpr std::size_t kTouchBuffer = 8;  // separate minima of one disc: a few at most
  void touch_candidate(const Candidate& candidate, const Eigen::Vector2d& p, ContourQuery* minima,
                       std::size_t& found, bool& inside) const noexcept;
  std::size_t touching_result(const Eigen::Vector2d& p, double radius, ContourQuery* minima, std::size_t found,
                              bool inside, ContourQuery* out, std::size_t capacity) const noexcept;
};

}  // namespace psdtrace
