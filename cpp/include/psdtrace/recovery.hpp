#pragma once
//! Contour recovery. For now: arc-length resampling of a polyline (the rest of the area,
//! encoder/PSD/fused paths and the tool-radius offset, comes later).
//!
//! A polyline is a row-major (N, 2) array of points (y, z) [m] in path order. Its arc length
//! s runs from 0 at the first point to L (the total length) at the last, along the segments.

#include <Eigen/Core>

#include "psdtrace/types.hpp"

namespace psdtrace {

//! Cumulative arc length s_i [m] at each point (s_0 = 0). Throws InvalidArgument unless
//! `points` has >= 2 finite rows.
Eigen::VectorXd arc_length(const Eigen::Ref<const RowMatrixX2d>& points);

//! `count` points evenly spaced in arc length, the first and last points kept exactly.
//! Zero-length segments (repeated points) are skipped. Throws InvalidArgument unless
//! `points` has >= 2 finite rows and a positive length, and count >= 2.
RowMatrixX2d resample_by_count(const Eigen::Ref<const RowMatrixX2d>& points, Eigen::Index count);

//! Evenly spaced points at most `spacing` [m] apart: count = ceil(L / spacing) + 1 stations
//! (so the actual spacing L / (count - 1) is <= spacing, both ends kept). A length that is an
//! exact multiple of spacing (within 1e-9 relative) gives the exact spacing.
RowMatrixX2d resample_by_spacing(const Eigen::Ref<const RowMatrixX2d>& points, double spacing);

//! Points of the polyline at the arc lengths `stations` (each clamped to [0, L]; any order).
//! No validation and no allocation: `points` must have >= 2 rows, `cumulative` must be its
//! arc_length(), `out` must have stations.size() rows.
void points_at_arc_length(const Eigen::Ref<const RowMatrixX2d>& points,
                          const Eigen::Ref<const Eigen::VectorXd>& cumulative,
                          const Eigen::Ref<const Eigen::VectorXd>& stations,
                          Eigen::Ref<RowMatrixX2d> out) noexcept;

}  // namespace psdtrace
