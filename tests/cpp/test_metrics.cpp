#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "psdtrace/error.hpp"
#include "psdtrace/metrics.hpp"

using psdtrace::RowMatrixX2d;

namespace {

double brute_distance(const RowMatrixX2d& curve, double y, double z) {
  double best = INFINITY;
  for (Eigen::Index i = 0; i + 1 < curve.rows(); ++i) {
    const Eigen::Vector2d a = curve.row(i).transpose(), b = curve.row(i + 1).transpose(), p(y, z);
    const Eigen::Vector2d e = b - a;
    const double t = e.squaredNorm() > 0 ? std::clamp((p - a).dot(e) / e.squaredNorm(), 0.0, 1.0) : 0.0;
    best = std::min(best, (a + t * e - p).norm());
  }
  return best;
}

RowMatrixX2d random_walk(std::mt19937_64& rng, int count, double step) {
  std::normal_distribution<double> noise(0.0, step);
  RowMatrixX2d points(count, 2);
  points.row(0) << 0.0, 0.0;
  for (int i = 1; i < count; ++i) {
    points(i, 0) = points(i - 1, 0) + noise(rng);
    points(i, 1) = points(i - 1, 1) + noise(rng);
  }
  return points;
}

double brute_frechet(const RowMatrixX2d& a, const RowMatrixX2d& b) {
  const Eigen::Index n = a.rows(), m = b.rows();
  Eigen::MatrixXd ca(n, m);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < m; ++j) {
      const double d = (a.row(i) - b.row(j)).norm();
      if (i == 0 && j == 0) ca(i, j) = d;
      else if (i == 0) ca(i, j) = std::max(ca(i, j - 1), d);
      else if (j == 0) ca(i, j) = std::max(ca(i - 1, j), d);
      else ca(i, j) = std::max(std::min({ca(i - 1, j), ca(i - 1, j - 1), ca(i, j - 1)}), d);
    }
  }
  return ca(n - 1, m - 1);
}

}  // namespace

TEST(MetricsIndex, ClosestMatchesBruteForceOnRandomCurves) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> where(-0.3, 0.3);
  for (int trial = 0; trial < 10; ++trial) {
    const RowMatrixX2d curve = random_walk(rng, 2 + 40 * trial, 0.01);
    const psdtrace::PolylineIndex index(curve);
    for (int q = 0; q < 500; ++q) {
      const double y = where(rng), z = where(rng);
      const psdtrace::ClosestPoint nearest = index.closest(y, z);
      ASSERT_NEAR(nearest.distance, brute_distance(curve, y, z), 1e-12);
      EXPECT_NEAR(std::hypot(nearest.y - y, nearest.z - z), nearest.distance, 1e-12);
    }
  }
}

TEST(MetricsIndex, FirstCrossingOfAVerticalLineWithAHorizontalOne) {
  RowMatrixX2d line(3, 2);
  line << -1.0, 0.002, 0.0, 0.002, 1.0, 0.002;
  const psdtrace::PolylineIndex index(line);
  EXPECT_NEAR(index.first_crossing(0.3, 0.0, 0.0, 1.0, 0.01), 0.002, 1e-15);
  EXPECT_EQ(index.first_crossing(0.3, 0.0, 0.0, -1.0, 0.01), INFINITY);
  EXPECT_EQ(index.first_crossing(0.3, 0.0, 0.0, 1.0, 0.001), INFINITY);  // out of range
  EXPECT_NEAR(index.first_crossing(0.3, 0.5, 0.0, -1.0, 1.0), 0.498, 1e-12);  // from outside the grid
}

TEST(Metrics, ShiftedLineHasOffsetAndRmsEqualToTheShift) {
  RowMatrixX2d truth(2, 2), recovered(101, 2);
  truth << -0.1, 0.0, 0.1, 0.0;
  for (int i = 0; i <= 100; ++i) recovered.row(i) << -0.09 + 0.0018 * i, 0.003;
  const psdtrace::ContourMetrics m = psdtrace::contour_metrics(recovered, truth);
  EXPECT_NEAR(m.rms, 0.003, 1e-15);
  EXPECT_NEAR(m.max, 0.003, 1e-15);
  EXPECT_NEAR(m.mean_offset_y, 0.0, 1e-15);
  EXPECT_NEAR(m.mean_offset_z, 0.003, 1e-15);
  // The truth's end vertices are 0.01 m beyond the recovered ends: hypot(0.01, 0.003).
  EXPECT_NEAR(m.hausdorff, std::hypot(0.01, 0.003), 1e-12);
  EXPECT_TRUE(std::isnan(m.corner_overshoot));
  EXPECT_TRUE(m.corner_index.empty());
}

TEST(Metrics, DiscreteFrechetMatchesTheFullTable) {
  std::mt19937_64 rng(9);
  for (int trial = 0; trial < 20; ++trial) {
    const RowMatrixX2d a = random_walk(rng, 1 + trial * 3, 0.01), b = random_walk(rng, 2 + trial * 5 % 37, 0.01);
    EXPECT_NEAR(psdtrace::discrete_frechet_distance(a, b), brute_frechet(a, b), 1e-15);
    EXPECT_NEAR(psdtrace::discrete_frechet_distance(b, a), brute_frechet(a, b), 1e-15);
  }
}

// The table of squared distances, whole (the reference for the banded search).
double table_frechet(const RowMatrixX2d& a, const RowMatrixX2d& b) {
  const Eigen::Index n = a.rows(), m = b.rows();
  std::vector<double> previous(static_cast<std::size_t>(m)), current(static_cast<std::size_t>(m));
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < m; ++j) {
      const double dy = a(i, 0) - b(j, 0), dz = a(i, 1) - b(j, 1);
      const double squared = dy * dy + dz * dz;
      const auto k = static_cast<std::size_t>(j);
      double reach = squared;
      if (i > 0 && j > 0) reach = std::min({previous[k], previous[k - 1], current[k - 1]});
      else if (i > 0) reach = previous[k];
      else if (j > 0) reach = current[k - 1];
      current[k] = std::max(squared, reach);
    }
    std::swap(previous, current);
  }
  return std::sqrt(previous[static_cast<std::size_t>(m - 1)]);
}

TEST(Metrics, DiscreteFrechetOfCloseAndOfFarCurvesIsTheWholeTablesValue) {
  // Close curves take the band of the table within a bound, far ones the whole table: both must
  // give the table's value (the same squared distances, the same min and max; to the last bits a
  // native build's fused multiply-adds may change). Kinds: a
  // noisy copy of a curve (noise from 0.1 to 100 mm: bands narrow to the whole table), the copy
  // run backwards, a copy that runs back and forth along the curve, a copy with outliers, two
  // identical curves, one point against many.
  std::mt19937_64 rng(17);
  std::uniform_int_distribution<int> count(1, 600);
  int checked = 0;
  for (int trial = 0; trial < 120; ++trial) {
    const int n = trial % 10 == 0 ? 1 : count(rng), m = count(rng);
    const int kind = trial % 5;
    std::normal_distribution<double> noise(0.0, 1e-4 * std::pow(10.0, (trial / 5) % 4));
    RowMatrixX2d a(n, 2), b(m, 2);
    for (int j = 0; j < m; ++j) {
      const double s = m > 1 ? static_cast<double>(j) / (m - 1) : 0.0;
      b.row(j) << 0.26 * s, 0.01 * std::sin(25.0 * s);
    }
    for (int i = 0; i < n; ++i) {
      double s = n > 1 ? static_cast<double>(i) / (n - 1) : 0.5;
      if (kind == 1) s = 1.0 - s;
      if (kind == 2) s = 0.5 + 0.5 * std::sin(9.0 * s - 1.5707963267948966);
      a.row(i) << 0.26 * s, 0.01 * std::sin(25.0 * s);
      if (kind != 3) a.row(i) += Eigen::RowVector2d(noise(rng), noise(rng));
      if (kind == 4 && i % 97 == 5) a(i, 1) += 0.02;  // an outlier
    }
    if (kind == 3 && n == m) a = b;
    const double expected = table_frechet(a, b);
    EXPECT_DOUBLE_EQ(psdtrace::discrete_frechet_distance(a, b), expected) << "trial " << trial << " n " << n << " m " << m;
    EXPECT_DOUBLE_EQ(psdtrace::discrete_frechet_distance(b, a), expected) << "trial " << trial;
    checked += static_cast<double>(n) * m > 4096.0;
  }
  EXPECT_GT(checked, 80);  // most trials are large enough for the band
  // A long noisy path against a short curve (a PSD path against its truth), and an exact copy.
  RowMatrixX2d truth(300, 2), path(20000, 2);
  std::normal_distribution<double> noise(0.0, 5e-4);
  for (int j = 0; j < 300; ++j) truth.row(j) << 0.26 * j / 299.0, 0.01 * std::sin(25.0 * j / 299.0);
  for (int i = 0; i < 20000; ++i) {
    const double s = i / 19999.0;
    path.row(i) << 0.26 * s + noise(rng), 0.01 * std::sin(25.0 * s) + noise(rng);
  }
  EXPECT_DOUBLE_EQ(psdtrace::discrete_frechet_distance(path, truth), table_frechet(path, truth));
  EXPECT_EQ(psdtrace::discrete_frechet_distance(truth, truth), 0.0);
}

TEST(Metrics, CornersAndOvershootOfAStep) {
  // Truth: a 90-degree step down at y = 0 (two corners); recovered: overshoots the top corner.
  RowMatrixX2d truth(4, 2);
  truth << 0.1, 0.0, 0.0, 0.0, 0.0, -0.02, -0.1, -0.02;
  const auto corners = psdtrace::find_corners(truth, 1.0471975511965976);
  ASSERT_EQ(corners.size(), 2u);
  EXPECT_EQ(corners[0], 1);
  EXPECT_EQ(corners[1], 2);
  RowMatrixX2d recovered(5, 2);
  recovered << 0.1, 0.0, -0.002, 0.0, -0.002, -0.02, -0.05, -0.02, -0.1, -0.02;
  const psdtrace::ContourMetrics m = psdtrace::contour_metrics(recovered, truth);
  ASSERT_EQ(m.corner_excursion.size(), 2u);
  EXPECT_NEAR(m.corner_overshoot, 0.002, 1e-15);
  EXPECT_NEAR(m.corner_excursion[0], 0.002, 1e-15);
  EXPECT_NEAR(m.corner_excursion[1], 0.0, 1e-15);  // (-0.002, -0.02) lies on the truth
}

TEST(Metrics, BumpOnATargetIsOneIntervalAtTheRightPlace) {
  RowMatrixX2d target(2, 2), recovered(2001, 2);
  target << -0.1, 0.0, 0.1, 0.0;
  const double width = 0.01, height = 0.001;
  for (int i = 0; i <= 2000; ++i) {
    const double y = -0.1 + 1e-4 * i;
    const double bump = std::abs(y - 0.02) < width / 2 ? height * 0.5 * (1 + std::cos(2 * M_PI * (y - 0.02) / width)) : 0.0;
    recovered.row(i) << y, bump;
  }
  psdtrace::TargetDeviationOptions options;
  options.tolerance = 5e-4;
  const psdtrace::TargetDeviation result = psdtrace::deviation_along_target(recovered, target, options);
  ASSERT_EQ(result.intervals.size(), 1u);
  // Target traversed towards +y: the station s = y + 0.1. Half height at |y - 0.02| = width/4.
  EXPECT_NEAR(result.intervals[0].start, 0.12 - width / 4, 2e-5);
  EXPECT_NEAR(result.intervals[0].end, 0.12 + width / 4, 2e-5);
  EXPECT_NEAR(result.intervals[0].peak, height, 1e-6);
  EXPECT_NEAR(result.intervals[0].peak_station, 0.12, 1e-4);
  // Traversed the other way, "material below" keeps the sign.
  const RowMatrixX2d reversed = target.colwise().reverse();
  const psdtrace::TargetDeviation back = psdtrace::deviation_along_target(recovered, reversed, options);
  ASSERT_EQ(back.intervals.size(), 1u);
  EXPECT_NEAR(back.intervals[0].peak, height, 1e-6);
  EXPECT_NEAR(back.intervals[0].peak_station, 0.08, 1e-4);
}

TEST(Metrics, BadOptionsNameTheField) {
  RowMatrixX2d line(2, 2);
  line << 0.0, 0.0, 1.0, 0.0;
  psdtrace::TargetDeviationOptions options;
  options.tolerance = 0.0;
  try {
    psdtrace::deviation_along_target(line, line, options);
    FAIL();
  } catch (const psdtrace::InvalidArgument& error) {
    EXPECT_NE(std::string(error.what()).find("tolerance must be > 0"), std::string::npos);
  }
  psdtrace::ContourMetricsOptions metrics;
  metrics.corner_window = -1.0;
  EXPECT_THROW(psdtrace::TruthComparison(line, metrics), psdtrace::InvalidArgument);
  RowMatrixX2d one(1, 2);
  one << 0.0, 0.0;
  try {
    psdtrace::contour_metrics(one, line);
    FAIL();
  } catch (const psdtrace::InvalidArgument& error) {
    EXPECT_NE(std::string(error.what()).find("recovered must have at least 2 points"), std::string::npos);
  }
}

TEST(MetricsIndex, NonFiniteQueriesAreHarmless) {
  RowMatrixX2d line(2, 2);
  line << 0.0, 0.0, 1.0, 0.0;
  const psdtrace::PolylineIndex index(line);
  EXPECT_TRUE(std::isnan(index.closest(std::nan(""), 0.0).distance));
  EXPECT_EQ(index.closest(INFINITY, 0.0).segment, -1);
  EXPECT_EQ(index.first_crossing(0.5, std::nan(""), 0.0, 1.0, 1.0), INFINITY);
}
