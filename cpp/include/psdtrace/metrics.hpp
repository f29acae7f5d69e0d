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

#include "psdtrace/polyline_index.hpp"
#include "psdtrace/types.hpp"

namespace psdtrace {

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
//! resampling). Exact; O(n m) time at worst, O(min(n, m)) memory. Close curves (a recovered
//! contour against its truth) cost only the band of the table whose cells are within about
//! the distance (between a lower bound and a coupling's, tried upward), curves far apart the
//! whole table (anti-diagonal wavefront). Throws when n m > 4e9.
double discrete_frechet_distance(const Eigen::Ref<const RowMatrixX2d>& a,
                                 const Eigen::Ref<const RowMatrixX2d>& b);

//! Discrete Fréchet distance after resampling both polylines with resample_by_spacing(spacing).
double frechet_distance(const Eigen::Ref<const RowMatrixX2d>& a,
                        const Eigen::Ref<const RowMatrixX2d>& b, double spacing);

//! Interior vertices where the direction turns by more than `angle` [rad] (in (0, pi)),
//! zero-length segments skipped. Indices into `polyline`, increasing.
std::vector<Eigen::Index> find_corners(const Eigen::Ref<const RowMatrixX2d>& polyline, double angle);

//! Where the material is, relative to a contour: decides which side is free space (where a
//! probe can be) and the sign of a deviation.
enum class MaterialSide {
  below,  //!< material on the -z side (the paper's surfaces): the free-space normal is the left
          //!< normal of the contour traversed towards +y, i.e. the left normal when the
          //!< contour's last point has a larger y than its first, the right normal otherwise
  right,  //!< material on the right of the contour in its point order: left normal = free space
  left,   //!< material on the left in its point order: right normal = free space
  above,  //!< material on the +z side (a ceiling): the mirror of `below`
};

//! +1 when the free space is on the left of `polyline` in its point order, -1 on the right.
double free_side_orientation(const Eigen::Ref<const RowMatrixX2d>& polyline, MaterialSide side) noexcept;

// ---- What a disc probe can touch -----------------------------------------------------------

//! A stretch of a contour that a disc probe of the given radius cannot touch.
struct UnreachableStretch {
  double start = 0.0;        //!< arc length along the contour where it begins [m]
  double end = 0.0;          //!< arc length where it ends [m]
  double start_y = 0.0;      //!< contour point at `start`, y [m]
  double start_z = 0.0;      //!< ... z [m]
  double end_y = 0.0;        //!< contour point at `end`, y [m]
  double end_z = 0.0;        //!< ... z [m]
  double depth = 0.0;        //!< largest gap between the contour and the probe's envelope in it [m]
  double length() const noexcept { return end - start; }  //!< [m]
};

struct ProbeReachOptions {
  MaterialSide material_side = MaterialSide::below;  //!< the free space is the other side
  double min_depth = 1.0e-6;     //!< stretches shallower than this are filleted but not listed [m] (>= 0)
  double arc_step = 0.017453292519943295;  //!< largest angle between points of a fillet arc [rad] (1°), in (0, pi/4]
  double sample_fraction = 0.125;  //!< contour sampled every sample_fraction * radius to find stretches, in (0, 1]
};

//! The contour as a disc probe of radius r can touch it, and what it cannot reach.
struct ProbeReach {
  RowMatrixX2d curve;  //!< the reachable curve (y, z) [m], in the contour's point order
  std::vector<UnreachableStretch> unreachable;  //!< stretches deeper than min_depth, increasing start
  double probe_radius = 0.0;  //!< [m]
};

//! The contour as a probe (a disc of radius `probe_radius` [m], >= 0) can touch it: the
//! boundary of the morphological opening, by the disc, of the free space on the free side of
//! the contour (the union of every disc position that does not penetrate the contour). A convex
//! stretch is kept as it is; a concave corner sharper than the radius (curvature radius below
//! r) becomes an arc of the disc touching both sides (a fillet). Where the probe cannot touch the
//! contour, the curve follows the disc: the contour point of a reachable stretch is kept, an
//! unreachable stretch is replaced by arcs (points every `arc_step`). Near the ends the disc may
//! hang beyond the contour; a stretch that reaches an end is left out of the curve.
//! `probe_radius` 0 gives the contour itself and no stretch. Throws InvalidArgument on a bad
//! contour or option, or when no point of the contour can be touched.
ProbeReach probe_reachable(const Eigen::Ref<const RowMatrixX2d>& contour, double probe_radius,
                           const ProbeReachOptions& options = {});

// ---- The traced span -----------------------------------------------------------------------

//! The polyline cut to the arc lengths [start, end] [m] (clamped to [0, L]): the points at
//! the cuts, and the polyline's own points strictly between. Throws unless start < end after
//! clamping.
RowMatrixX2d cut_to_span(const Eigen::Ref<const RowMatrixX2d>& polyline, double start, double end);

//! Smallest and largest arc length along `curve` [m] of the closest points of `points`
//! (the span of `curve` that `points` cover). Throws on empty or non-finite points.
Eigen::Vector2d covered_span(const PolylineIndex& curve, const Eigen::Ref<const RowMatrixX2d>& points);

struct ContourMetricsOptions {
  double frechet_spacing = 2.0e-4;  //!< common arc-length spacing for the discrete Fréchet distance [m]
  double hausdorff_densify = 0.0;   //!< 0 = vertices only (shapely default), else in (0, 1] [-]
  double corner_angle = 1.0471975511965976;  //!< turn above which a truth vertex is a corner [rad] (60°)
  double corner_window = 5.0e-3;    //!< arc-length half-width of the window around a corner [m]
  double probe_radius = 0.0;        //!< compare with the truth as a disc of this radius touches it (probe_reachable) [m]; 0 = the sharp truth
  MaterialSide material_side = MaterialSide::below;  //!< free side of the truth, for probe_radius
  double probe_min_depth = 1.0e-6;  //!< unreachable stretches shallower than this are not listed [m]
  bool orient_frechet = true;       //!< reverse the recovered contour for the Fréchet distance when it runs against the truth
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
  bool reversed = false;          //!< the recovered contour ran against the truth (reversed for Fréchet)
  double span_start = 0.0;        //!< arc length along the sharp truth where the compared truth begins [m]
  double span_end = 0.0;          //!< ... where it ends [m] (the truth's length when not trimmed)
  double truth_length = 0.0;      //!< length of the compared truth (trimmed, probe-reachable) [m]
  RowMatrixX2d corner_point;      //!< (y, z) of each corner of the sharp truth [m]
  std::vector<UnreachableStretch> unreachable;  //!< stretches of the truth the probe cannot touch (arc length along the sharp truth)
};

//! The true contour, indexed once, against which recovered contours are measured.
//! The truth is prepared once: made probe-reachable (options.probe_radius, on the whole truth,
//! so its ends are right), then cut to the traced span when one is given, corners found on the
//! sharp truth. Every metric is then over the traced span only.
class TruthComparison {
 public:
  //! Validates the options and the truth (field names "truth", "frechet_spacing", ...).
  TruthComparison(const Eigen::Ref<const RowMatrixX2d>& truth, const ContourMetricsOptions& options = {});

  //! As above, with the truth cut to the arc-length span covered by `traced` (>= 1 finite
  //! point, e.g. the true contact points of a run: what the tool traced), widened by `margin` [m].
  TruthComparison(const Eigen::Ref<const RowMatrixX2d>& truth, const ContourMetricsOptions& options,
                  const Eigen::Ref<const RowMatrixX2d>& traced, double margin = 0.0);

  //! Every metric of `recovered` (>= 2 finite points, positive length; field "recovered").
  ContourMetrics evaluate(const Eigen::Ref<const RowMatrixX2d>& recovered) const;

  const ContourMetricsOptions& options() const noexcept { return options_; }
  const PolylineIndex& truth() const noexcept { return truth_; }
  const std::vector<Eigen::Index>& corners() const noexcept { return corners_; }
  //! The compared truth (probe-reachable, trimmed) (y, z) [m].
  const RowMatrixX2d& compared_truth() const noexcept { return truth_.points(); }

 private:
  struct Prepared;
  static Prepared prepare(const Eigen::Ref<const RowMatrixX2d>& truth, const ContourMetricsOptions& options,
                          const Eigen::Ref<const RowMatrixX2d>* traced, double margin);
  TruthComparison(const ContourMetricsOptions& options, Prepared&& prepared);

  ContourMetricsOptions options_;
  PolylineIndex truth_;
  std::vector<Eigen::Index> corners_;       // vertices of the sharp, trimmed truth
  RowMatrixX2d corner_point_;               // their (y, z)
  std::vector<double> corner_station_;      // arc length of each along the compared truth
  std::vector<UnreachableStretch> unreachable_;
  double span_start_ = 0.0, span_end_ = 0.0;
};

//! TruthComparison(truth, options).evaluate(recovered).
ContourMetrics contour_metrics(const Eigen::Ref<const RowMatrixX2d>& recovered,
                               const Eigen::Ref<const RowMatrixX2d>& truth,
                               const ContourMetricsOptions& options = {});


struct TargetDeviationOptions {
  double station_spacing = 1.0e-4;     //!< arc-length spacing of the target stations [m]
  double tolerance = 5.0e-4;           //!< |deviation| above this is reported as an interval [m]
  double max_normal_distance = 0.05;   //!< search range along the normal, each side [m]
  double merge_gap = 0.0;              //!< same-sign intervals less than this apart are merged [m]
  MaterialSide material_side = MaterialSide::below;
  double probe_radius = 0.0;           //!< radius of the tool that made the recovered contour [m]: where it cannot reach the target (probe_reachable), intervals are marked not reachable; 0 = no such marking
  double probe_min_depth = 1.0e-6;     //!< unreachable stretches shallower than this are ignored [m]
};

//! A run of stations where the deviation exceeds the tolerance with one sign.
struct DeviationInterval {
  double start = 0.0;         //!< arc length along the target where it begins [m] (interpolated)
  double end = 0.0;           //!< arc length where it ends [m]
  double peak = 0.0;          //!< signed deviation of largest magnitude in it [m]
  double peak_station = 0.0;  //!< arc length of the peak [m]
  double start_y = 0.0, start_z = 0.0;  //!< target point at `start` [m] (deviation_along_target only)
  double end_y = 0.0, end_z = 0.0;      //!< target point at `end` [m]
  bool reachable = true;      //!< false: inside a stretch of the target a probe of radius probe_radius cannot touch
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
  std::vector<DeviationInterval> intervals;  //!< where |deviation| > tolerance, split at the unreachable stretches
  std::vector<UnreachableStretch> unreachable;  //!< stretches of the target the probe cannot touch (probe_radius > 0)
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
