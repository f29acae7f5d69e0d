// What a disc probe can touch, the traced span and the Fréchet orientation of the metrics.
// (The comparison with an independent morphological opening is in tests/python/test_metrics_probe.py.)
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "psdtrace/error.hpp"
#include "psdtrace/metrics.hpp"

using psdtrace::RowMatrixX2d;

namespace {

RowMatrixX2d corner(double sign = 1.0) {
  RowMatrixX2d points(3, 2);
  points << -0.05, 0.0, 0.0, 0.0, 0.0, sign * 0.05;
  return points;
}

// Sampled disc of radius r at c does not enter the material below a graph-like contour: every
// point of the reachable curve is at distance >= r from... checked through the invariant that
// each curve point is within r of an admissible centre and no contour point is inside a disc.
double distance_to_polyline(const RowMatrixX2d& curve, double y, double z) {
  double best = INFINITY;
  for (Eigen::Index i = 0; i + 1 < curve.rows(); ++i) {
    const Eigen::Vector2d a = curve.row(i).transpose(), b = curve.row(i + 1).transpose(), p(y, z);
    const Eigen::Vector2d e = b - a;
    const double t = e.squaredNorm() > 0 ? std::clamp((p - a).dot(e) / e.squaredNorm(), 0.0, 1.0) : 0.0;
    best = std::min(best, (a + t * e - p).norm());
  }
  return best;
}

}  // namespace

TEST(ProbeReachable, RightAngleCornerBecomesAQuarterCircle) {
  const double r = 0.004;
  const psdtrace::ProbeReach reach = psdtrace::probe_reachable(corner(), r);
  ASSERT_EQ(reach.unreachable.size(), 1u);
  const auto& stretch = reach.unreachable[0];
  EXPECT_NEAR(stretch.start, 0.05 - r, 1e-9);
  EXPECT_NEAR(stretch.end, 0.05 + r, 1e-9);
  EXPECT_NEAR(stretch.length(), 2 * r, 1e-9);
  EXPECT_NEAR(stretch.start_y, -r, 1e-9);
  EXPECT_NEAR(stretch.end_z, r, 1e-9);
  EXPECT_NEAR(stretch.depth, r * (std::sqrt(2.0) - 1.0), 1e-3 * r);
  // The fillet lies on the circle of centre (-r, r).
  int on_arc = 0;
  for (Eigen::Index i = 0; i < reach.curve.rows(); ++i) {
    const double y = reach.curve(i, 0), z = reach.curve(i, 1);
    if (y > -r + 1e-9 && y < -1e-9 && z < r - 1e-9) {
      EXPECT_NEAR(std::hypot(y + r, z - r), r, 1e-9);
      ++on_arc;
    }
  }
  EXPECT_GE(on_arc, 80);
}

TEST(ProbeReachable, MaterialAboveMirrorsTheCorner) {
  psdtrace::ProbeReachOptions options;
  options.material_side = psdtrace::MaterialSide::above;
  const psdtrace::ProbeReach reach = psdtrace::probe_reachable(corner(-1.0), 0.004, options);
  ASSERT_EQ(reach.unreachable.size(), 1u);
  EXPECT_NEAR(reach.unreachable[0].length(), 0.008, 1e-9);
  // Seen from below, a step down then a floor is convex: nothing unreachable.
  EXPECT_TRUE(psdtrace::probe_reachable(corner(-1.0), 0.004).unreachable.empty());
}

TEST(ProbeReachable, NoPointOfTheCurveIsInsideTheMaterialAndNoContourPointIsCut) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> height(-0.02, 0.02);
  for (int trial = 0; trial < 20; ++trial) {
    RowMatrixX2d contour(16, 2);
    for (int i = 0; i < 16; ++i) {
      contour(i, 0) = 0.01 * i;
      contour(i, 1) = height(rng);
    }
    const double r = 0.003;
    const psdtrace::ProbeReach reach = psdtrace::probe_reachable(contour, r);
    for (Eigen::Index i = 0; i < reach.curve.rows(); ++i) {
      // Each curve point lies on or above the contour (graph): z >= contour z at its y.
      const double y = reach.curve(i, 0), z = reach.curve(i, 1);
      const Eigen::Index k = std::min<Eigen::Index>(14, static_cast<Eigen::Index>(std::floor(y / 0.01)));
      const double t = std::clamp((y - contour(k, 0)) / 0.01, 0.0, 1.0);
      const double below = contour(k, 1) + t * (contour(k + 1, 1) - contour(k, 1));
      EXPECT_GE(z, below - 1e-9) << "trial " << trial << " point " << i;
    }
    // Reachable contour points (outside every stretch) are on the curve.
    for (int i = 0; i < 16; ++i) {
      const double s = [&] {
        double total = 0.0;
        for (int j = 1; j <= i; ++j) total += (contour.row(j) - contour.row(j - 1)).norm();
        return total;
      }();
      bool inside = false;
      for (const auto& stretch : reach.unreachable) inside = inside || (s >= stretch.start - 1e-9 && s <= stretch.end + 1e-9);
      if (!inside && i > 0 && i < 15) {
        EXPECT_LT(distance_to_polyline(reach.curve, contour(i, 0), contour(i, 1)), 1.0e-6);  // min_depth
      }
    }
  }
}

TEST(ProbeReachable, BadInputNamesTheField) {
  EXPECT_THROW(psdtrace::probe_reachable(corner(), -1.0), psdtrace::InvalidArgument);
  EXPECT_THROW(psdtrace::probe_reachable(corner(), NAN), psdtrace::InvalidArgument);
  psdtrace::ProbeReachOptions options;
  options.arc_step = 0.0;
  EXPECT_THROW(psdtrace::probe_reachable(corner(), 0.001, options), psdtrace::InvalidArgument);
  RowMatrixX2d one(1, 2);
  one << 0.0, 0.0;
  EXPECT_THROW(psdtrace::probe_reachable(one, 0.001), psdtrace::InvalidArgument);
}

TEST(TruthComparison, FrechetIsOrientedAndTheSpanIsTrimmed) {
  const int n = 401;
  RowMatrixX2d truth(n, 2), reversed(n, 2);
  for (int i = 0; i < n; ++i) {
    truth(i, 0) = -0.1 + 0.2 * i / (n - 1);
    truth(i, 1) = 0.0;
  }
  for (int i = 0; i < n; ++i) reversed.row(i) = truth.row(n - 1 - i) + Eigen::RowVector2d(0.0, 0.001);
  const psdtrace::ContourMetrics oriented = psdtrace::contour_metrics(reversed, truth);
  EXPECT_TRUE(oriented.reversed);
  EXPECT_NEAR(oriented.frechet, 0.001, 1e-9);
  psdtrace::ContourMetricsOptions raw;
  raw.orient_frechet = false;
  EXPECT_GT(psdtrace::contour_metrics(reversed, truth, raw).frechet, 0.19);

  // Half of the truth traced: Hausdorff over the span is the offset, over the whole truth 0.05 m.
  const RowMatrixX2d half = reversed.middleRows(100, 201);
  EXPECT_NEAR(psdtrace::contour_metrics(half, truth).hausdorff, std::hypot(0.05, 0.001), 1e-9);
  const psdtrace::TruthComparison span(truth, {}, half);
  const psdtrace::ContourMetrics trimmed = span.evaluate(half);
  EXPECT_NEAR(trimmed.hausdorff, 0.001, 1e-9);
  EXPECT_NEAR(trimmed.span_start, 0.05, 1e-9);
  EXPECT_NEAR(trimmed.span_end, 0.15, 1e-9);
  EXPECT_NEAR(trimmed.truth_length, 0.1, 1e-9);
}

TEST(TruthComparison, CornersSurviveTheProbeFillet) {
  psdtrace::ContourMetricsOptions options;
  options.probe_radius = 0.005;
  RowMatrixX2d recovered(2, 2);
  recovered << -0.04, 0.001, -0.001, 0.04;
  const psdtrace::ContourMetrics result = psdtrace::contour_metrics(recovered, corner(), options);
  ASSERT_EQ(result.corner_index.size(), 1u);
  EXPECT_EQ(result.unreachable.size(), 1u);
  EXPECT_NEAR(result.corner_point(0, 0), 0.0, 1e-12);
}

TEST(CutToSpan, KeepsTheInnerPointsAndInterpolatesTheEnds) {
  RowMatrixX2d line(3, 2);
  line << 0.0, 0.0, 1.0, 0.0, 1.0, 1.0;
  const RowMatrixX2d cut = psdtrace::cut_to_span(line, 0.5, 1.5);
  ASSERT_EQ(cut.rows(), 3);
  EXPECT_DOUBLE_EQ(cut(0, 0), 0.5);
  EXPECT_DOUBLE_EQ(cut(1, 0), 1.0);
  EXPECT_DOUBLE_EQ(cut(2, 1), 0.5);
  EXPECT_THROW(psdtrace::cut_to_span(line, 1.0, 1.0), psdtrace::InvalidArgument);
}
