// The one PolylineIndex (psdtrace/polyline_index.hpp) shared by the metrics and the simulated
// world's Contour, against brute force over every segment on seeded random polylines.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "psdtrace/polyline_index.hpp"
#include "psdtrace/sim/contour.hpp"

using psdtrace::RowMatrixX2d;

namespace {

// A random walk of n points with steps up to `step` (some of them zero: repeated points).
RowMatrixX2d walk(std::mt19937_64& rng, int n, double step) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  RowMatrixX2d points(n, 2);
  points.row(0) << 0.0, 0.0;
  for (int i = 1; i < n; ++i) {
    if (i % 17 == 0) {
      points.row(i) = points.row(i - 1);
    } else {
      points.row(i) = points.row(i - 1) + step * Eigen::RowVector2d(unit(rng), unit(rng));
    }
  }
  return points;
}

double segment_distance(const RowMatrixX2d& p, Eigen::Index s, double y, double z) {
  const Eigen::Vector2d a = p.row(s).transpose(), b = p.row(s + 1).transpose(), q(y, z);
  const Eigen::Vector2d e = b - a;
  const double t = e.squaredNorm() > 0.0 ? std::clamp((q - a).dot(e) / e.squaredNorm(), 0.0, 1.0) : 0.0;
  return (q - (a + t * e)).norm();
}

}  // namespace

TEST(PolylineIndex, ClosestWithinAndSegmentsNearMatchBruteForce) {
  std::mt19937_64 rng(1234);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int trial = 0; trial < 12; ++trial) {
    const RowMatrixX2d curve = walk(rng, 3 + 37 * trial, 0.002 + 0.004 * (trial % 3));
    const psdtrace::PolylineIndex index(curve);
    const Eigen::Index segments = index.segment_count();
    std::vector<std::int32_t> near(4096);
    for (int q = 0; q < 300; ++q) {
      const double y = 0.08 * unit(rng), z = 0.08 * unit(rng);
      const double reach = 0.02 * std::abs(unit(rng));
      std::vector<double> distances(static_cast<std::size_t>(segments));
      for (Eigen::Index s = 0; s < segments; ++s) distances[static_cast<std::size_t>(s)] = segment_distance(curve, s, y, z);
      const double nearest = *std::min_element(distances.begin(), distances.end());
      // closest(): the nearest distance; closest_within(): the same, or false beyond reach.
      const psdtrace::ClosestPoint c = index.closest(y, z);
      ASSERT_NEAR(c.distance, nearest, 1e-12);
      psdtrace::ClosestPoint within;
      const bool found = index.closest_within(y, z, reach, within);
      if (nearest < reach * (1.0 - 1e-9)) {
        ASSERT_TRUE(found);
        EXPECT_EQ(within.segment, c.segment);
        EXPECT_EQ(within.distance, c.distance);
      } else if (nearest > reach * (1.0 + 1e-9)) {
        EXPECT_FALSE(found);
      }
      // segments_near(): ascending, unique, and holds every segment within reach.
      const std::size_t count = index.segments_near(y, z, reach, near.data(), near.size());
      ASSERT_LE(count, near.size());
      EXPECT_TRUE(std::is_sorted(near.begin(), near.begin() + static_cast<std::ptrdiff_t>(count)));
      EXPECT_EQ(std::adjacent_find(near.begin(), near.begin() + static_cast<std::ptrdiff_t>(count)),
                near.begin() + static_cast<std::ptrdiff_t>(count));
      for (Eigen::Index s = 0; s < segments; ++s) {
        if (distances[static_cast<std::size_t>(s)] <= reach) {
          EXPECT_TRUE(std::binary_search(near.begin(), near.begin() + static_cast<std::ptrdiff_t>(count),
                                         static_cast<std::int32_t>(s)))
              << "trial " << trial << " segment " << s;
        }
      }
    }
    // Too small a buffer: capacity + 1, so the caller knows to examine everything.
    std::int32_t one[1];
    EXPECT_EQ(index.segments_near(0.0, 0.0, 1.0, one, 1), 2u);  // every curve here has >= 2 segments
  }
  // Non-finite queries.
  const psdtrace::PolylineIndex index(walk(rng, 10, 0.01));
  psdtrace::ClosestPoint out;
  EXPECT_FALSE(index.closest_within(NAN, 0.0, 1.0, out));
  EXPECT_FALSE(index.closest_within(0.0, 0.0, -1.0, out));
  std::int32_t ids[8];
  EXPECT_EQ(index.segments_near(INFINITY, 0.0, 1.0, ids, 8), 0u);
}

TEST(PolylineIndex, TheContourUsesItAndAgreesWithBruteForce) {
  // The world's closest point (through the shared index) on random height profiles.
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int trial = 0; trial < 6; ++trial) {
    const int n = 20 + 60 * trial;
    RowMatrixX2d points(n, 2);
    for (int i = 0; i < n; ++i) points.row(i) << 0.11 - 0.22 * i / (n - 1), 0.02 * unit(rng);
    const psdtrace::Contour contour(points);
    for (int q = 0; q < 200; ++q) {
      const Eigen::Vector2d p(0.12 * unit(rng), 0.05 * unit(rng));
      double nearest = INFINITY;
      for (Eigen::Index s = 0; s + 1 < n; ++s) nearest = std::min(nearest, segment_distance(points, s, p.x(), p.y()));
      const psdtrace::ContourQuery c = contour.closest(p);
      ASSERT_NEAR(std::abs(c.signed_distance), nearest, 1e-12);
      psdtrace::ContourQuery within;
      EXPECT_EQ(contour.closest_within(p, nearest * 1.001, within), true);
      EXPECT_EQ(contour.closest_within(p, nearest * 0.999, within), false);
    }
  }
}
