#pragma once
//! Metrics of a recovered contour against the true contour, and the signed deviation of a
//! recovered contour from a target contour (what is left to remove, section V of the paper).
//!
//! Contours are polylines: row-major (N, 2) arrays of points (y, z) [m] in path order, N >= 2,
//! finite, positive length. "The curve" of a polyline is the union of its segments.
//!
//! Definitions (all distances in metres):
//! - point-to-curve distance of a point p to a polyline C: min over the segments of C of the
//!   Euclidean distance from p to the segment; the closest point c(p) is where it is reached.
//! - rms / max: over the recovered points p_i, sqrt(mean d(p_i, truth)^2) and max d(p_i, truth).
//! - mean_offset_y / mean_offset_z: mean over the recovered points of p_i - c(p_i), per axis
//!   (recovered minus truth; positive = the recovered contour lies towards +y / +z).
//! - hausdorff: max( max_{a in vertices(A)} d(a, curve B), max_{b in vertices(B)} d(b, curve A) ),
//!   vertices to curve, the definition of GEOS/shapely `hausdorff_distance(a, b)`; with
//!   `hausdorff_densify` f in (0, 1], each segment also contributes the points p0 + i/k (p1 - p0),
//!   i = 0..k-1, k = round(1/f) (shapely's `densify=f`), approaching the exact curve distance.
//! - frechet: the discrete Fréchet distance between both contours resampled to one arc-length
//!   spacing (`frechet_spacing`, see resample_by_spacing).
//! - corner_overshoot: corners are the interior vertices of the truth where the direction turns
//!   by more than `corner_angle` (zero-length segments skipped); the overshoot is the largest
//!   d(p_i, truth) over the recovered points whose closest truth point lies within arc length
//!   `corner_window` of a corner. NaN when the truth has no corner or no point is in a window.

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
//! milliseconds). The points are copied; queries are const and thread-safe.
class PolylineIndex {
 public:
  //! Throws InvalidArgument naming `field` unless `polyline` has >= 2 finite points.
  explicit PolylineIndex(const Eigen::Ref<const RowMatrixX2d>& polyline, const char* field = "polyline");

  //! Closest point of the polyline to (y, z) (distance NaN, segment -1 for a non-finite query).
  ClosestPoint closest(double y, double z) const noexcept;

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
  void test_segment(std::int32_t segment, double y, double z, ClosestPoint& best,
                    double& best_squared) const noexcept;

  RowMatrixX2d points_;
  Eigen::VectorXd cumulative_;
  double origin_y_ = 0.0, origin_z_ = 0.0, cell_ = 1.0;
  long long cells_y_ = 1, cells_z_ = 1;
  std::vector<std::int32_t> cell_start_;  // CSR: segments of cell c in [start[c], start[c+1])
  std::vector<std::int32_t> cell_segments_;
};

//! Point-to-curve distances of `points` to the indexed polyline, and the closest points.
//! `distance` and `closest` must have points.rows() rows. Throws InvalidArgument on a size
//! mismatch or non-finite points.
void closest_points(const Eigen::Ref<const RowMatrixX2d>& points, const PolylineIndex& curve,
                    Eigen::Ref<Eigen::VectorXd> distance, Eigen::Ref<RowMatrixX2d> closest);

//! Symmetric Hausdorff distance, vertices to curve (see the top of this file); `densify` = 0
//! for vertices only, or in (0, 1] as shapely's `densify`.
double hausdorff_distance(const Eigen::Ref<const RowMatrixX2d>& a,
                          const Eigen::Ref<const RowMatrixX2d>& b, double densify = 0.0);

//! Discrete Fréchet distance between the vertex sequences of `a` and `b` as given (no
//! resampling): O(n m) time, O(min(n, m)) memory. Throws when n m > 4e9.
double discrete_frechet_distance(const Eigen::Ref<const RowMatrixX2d>& a,
                                 const Eigen::Ref<const RowMatrixX2d>& b);

//! Discrete Fréchet distance after resampling both polylines with resample_by_spacing(spacing).
double frechet_distance(const Eigen::Ref<const RowMatrixX2d>& a,
                        const Eigen::Ref<const RowMatrixX2d>& b, double spacing);

//! Interior vertices where the direction turns by more than `angle` [rad] (in (0, pi)),
//! zero-length segments skipped. Indices into `polyline`, increasing.
std::vector<Eigen::Index> find_corners(const Eigen::Ref<const RowMatrixX2d>& polyline, double angle);

struct ContourMetricsOptions {
  double frechet_spacing = 2.0e-4;  //!< common arc-length spacing for the discrete Fréchet distance [m]
  double hausdorff_densify = 0.0;   //!< 0 = vertices only (shapely default), else in (0, 1] [-]
  double corner_angle = 1.0471975511965976;  //!< turn above which a truth vertex is a corner [rad] (60°)
  double corner_window = 5.0e-3;    //!< arc-length half-width of the window around a corner [m]
};

struct ContourMetrics {
  double rms = 0.0;                //!< RMS point-to-curve distance, recovered -> truth [m]
  double max = 0.0;                //!< largest point-to-curve distance [m]
  double hausdorff = 0.0;          //!< symmetric Hausdorff distance [m]
  double frechet = 0.0;            //!< discrete Fréchet distance after resampling [m]
  double mean_offset_y = 0.0;      //!< mean of (recovered - closest truth point) in y [m]
  double mean_offset_z = 0.0;      //!< mean of (recovered - closest truth point) in z [m]
  double corner_overshoot = 0.0;   //!< largest excursion near a corner [m]; NaN without corners
  std::vector<double> corner_excursion;   //!< per corner [m] (NaN: no point in its window)
  std::vector<Eigen::Index> corner_index;  //!< truth vertex of each corner
  Eigen::Index point_count = 0;   //!< recovered points used
};

//! The true contour, indexed once, against which recovered contours are measured.
class TruthComparison {
 public:
  //! Validates the options and the truth (field names "truth", "frechet_spacing", ...).
  TruthComparison(const Eigen::Ref<const RowMatrixX2d>& truth, const ContourMetricsOptions& options = {});

  //! Every metric of `recovered` (>= 2 finite points, positive length; field "recovered").
  ContourMetrics evaluate(const Eigen::Ref<const RowMatrixX2d>& recovered) const;

  const ContourMetricsOptions& options() const noexcept { return options_; }
  const PolylineIndex& truth() const noexcept { return truth_; }
  const std::vector<Eigen::Index>& corners() const noexcept { return corners_; }

 private:
  ContourMetricsOptions options_;
  PolylineIndex truth_;
  std::vector<Eigen::Index> corners_;
};

//! TruthComparison(truth, options).evaluate(recovered).
ContourMetrics contour_metrics(const Eigen::Ref<const RowMatrixX2d>& recovered,
                               const Eigen::Ref<const RowMatrixX2d>& truth,
                               const ContourMetricsOptions& options = {});

// ---- Against a target contour ------------------------------------------------------------

//! Where the material is, relative to the target contour: decides the sign of the deviation.
enum class MaterialSide {
  below,  //!< material on the -z side (the paper's surfaces): the free-space normal is the left
          //!< normal of the target traversed towards +y, i.e. the left normal when the target's
          //!< last point has a larger y than its first, the right normal otherwise
  right,  //!< material on the right of the target in its point order: left normal = free space
  left,   //!< material on the left in its point order: right normal = free space
};

struct TargetDeviationOptions {
  double station_spacing = 1.0e-4;     //!< arc-length spacing of the target stations [m]
  double tolerance = 5.0e-4;           //!< |deviation| above this is reported as an interval [m]
  double max_normal_distance = 0.05;   //!< search range along the normal, each side [m]
  double merge_gap = 0.0;              //!< same-sign intervals less than this apart are merged [m]
  MaterialSide material_side = MaterialSide::below;
};

//! A run of stations where the deviation exceeds the tolerance with one sign.
struct DeviationInterval {
  double start = 0.0;         //!< arc length along the target where it begins [m] (interpolated)
  double end = 0.0;           //!< arc length where it ends [m]
  double peak = 0.0;          //!< signed deviation of largest magnitude in it [m]
  double peak_station = 0.0;  //!< arc length of the peak [m]
};

//! Signed deviation of the recovered contour along the target.
//! At each station q (arc length s along the target, its own point order) with unit normal n
//! pointing into free space, the deviation is the lambda of smallest |lambda| where the line
//! q + lambda n crosses the recovered contour, |lambda| <= max_normal_distance: positive =
//! the recovered surface is outside the target = material left to remove; negative = too much
//! removed. NaN where the normal line does not meet the recovered contour (not covered).
//! The normal at a station inside a segment is that segment's; at a vertex, the bisector.
struct TargetDeviation {
  Eigen::VectorXd station;     //!< arc length along the target [m]
  RowMatrixX2d point;          //!< station points on the target [m]
  RowMatrixX2d normal;         //!< unit normals towards free space
  Eigen::VectorXd deviation;   //!< signed deviation [m], NaN where not covered
  std::vector<DeviationInterval> intervals;  //!< where |deviation| > tolerance
};

//! Throws InvalidArgument naming the field ("recovered", "target", "tolerance", ...).
TargetDeviation deviation_along_target(const Eigen::Ref<const RowMatrixX2d>& recovered,
                                       const Eigen::Ref<const RowMatrixX2d>& target,
                                       const TargetDeviationOptions& options = {});

//! Runs of `deviation` beyond +tolerance or below -tolerance over increasing `station`; the
//! ends are interpolated linearly to where the deviation crosses the tolerance, NaN breaks a run.
//! Consecutive runs of the same sign whose gap (next start - previous end) is below
//! `merge_gap` [m] are merged into one (noise chattering around the tolerance).
std::vector<DeviationInterval> deviation_intervals(const Eigen::Ref<const Eigen::VectorXd>& station,
                                                   const Eigen::Ref<const Eigen::VectorXd>& deviation,
                                                   double tolerance, double merge_gap = 0.0);

// ---------------------------------------------------------------------------------------------
//! Best translation of a recovered contour onto the truth (iterated closest point, translation
//! only): t minimising the mean squared point-to-curve distance of recovered + t, found by
//! t <- t + mean(closest(p + t) - (p + t)) from t = 0 until the step is below `tolerance`. A
//! shift (backlash) shows in `translation`; what is left, `rms_after`, is the shape error and
//! the noise. A local minimum: start-to-truth offsets well below the curve's feature size.
struct TranslationFit {
  Eigen::Vector2d translation{0.0, 0.0};  //!< truth minus recovered: add to the recovered contour [m]
  double rms_after = 0.0;                 //!< RMS point-to-curve distance after the translation [m]
  double max_after = 0.0;                 //!< max point-to-curve distance after it [m]
  int iterations = 0;                     //!< ICP iterations run
  bool converged = false;                 //!< the last step was below tolerance
};

//! Throws InvalidArgument on an empty or non-finite `recovered`, max_iterations < 1 or a bad
//! tolerance. `translate_z` false fits a shift along y only.
TranslationFit fit_translation(const Eigen::Ref<const RowMatrixX2d>& recovered, const PolylineIndex& truth,
                               bool translate_z = true, int max_iterations = 200, double tolerance = 1.0e-8);

}  // namespace psdtrace
