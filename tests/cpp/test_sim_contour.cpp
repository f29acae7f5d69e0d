#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>
#include <limits>
#include <random>

#include "psdtrace/error.hpp"
#include "psdtrace/sim/contour.hpp"

using psdtrace::Contour;
using psdtrace::ContourQuery;
using psdtrace::RowMatrixX2d;

namespace {

// Brute force over every segment: closest point, distance and arc length (independent of the
// grid). Returns the index of the best segment and its foot parameter.
struct Brute {
  Eigen::Vector2d point;
  double distance;
  double arc_length;
};

Brute brute_force(const RowMatrixX2d& points, const Eigen::Vector2d& p) {
  Brute best{{0, 0}, std::numeric_limits<double>::infinity(), 0};
  double arc = 0.0;
  for (Eigen::Index i = 0; i + 1 < points.rows(); ++i) {
    const Eigen::Vector2d a = points.row(i).transpose(), b = points.row(i + 1).transpose();
    const double length = (b - a).norm();
    const double t = std::clamp((p - a).dot(b - a) / (length * length), 0.0, 1.0);
    const Eigen::Vector2d foot = a + t * (b - a);
    const double d = (p - foot).norm();
    if (d < best.distance) best = {foot, d, arc + t * length};
    arc += length;
  }
  return best;
}

// Inside/outside of a height profile z(y) given as a polyline monotone in y: below = material.
double height_at(const RowMatrixX2d& points, double y) {
  for (Eigen::Index i = 0; i + 1 < points.rows(); ++i) {
    const double y0 = points(i, 0), y1 = points(i + 1, 0);
    if ((y - y0) * (y - y1) <= 0.0 && y0 != y1) {
      return points(i, 1) + (y - y0) / (y1 - y0) * (points(i + 1, 1) - points(i, 1));
    }
  }
  return std::numeric_limits<double>::quiet_NaN();
}

RowMatrixX2d points_of(const Contour& contour) {
  RowMatrixX2d points(static_cast<Eigen::Index>(contour.point_count()), 2);
  contour.copy_points(points);
  return points;
}

}  // namespace

TEST(SimContour, SinusoidClosestPointMatchesBruteForce) {
  const Contour contour = Contour::sinusoid();
  const RowMatrixX2d points = points_of(contour);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> ys(-0.1, 0.1), zs(-0.06, 0.06);
  for (int trial = 0; trial < 3000; ++trial) {
    const Eigen::Vector2d p(ys(rng), zs(rng));
    const ContourQuery q = contour.closest(p);
    const Brute ref = brute_force(points, p);
    ASSERT_NEAR(std::abs(q.signed_distance), ref.distance, 1e-12) << p.transpose();
    ASSERT_NEAR((q.closest_point - ref.point).norm(), 0.0, 1e-9) << p.transpose();
    ASSERT_NEAR(q.arc_length, ref.arc_length, 1e-9);
    // Sign: + above the profile (free space), - below (material).
    const double h = height_at(points, p.x());
    if (std::abs(p.y() - h) > 1e-9) EXPECT_EQ(q.signed_distance > 0, p.y() > h) << p.transpose();
    // Normal: unit, along (p - closest) with the sign of the distance, tangent perpendicular.
    EXPECT_NEAR(q.normal.norm(), 1.0, 1e-12);
    EXPECT_NEAR(q.normal.dot(q.tangent), 0.0, 1e-12);
    if (ref.distance > 1e-6) {
      const Eigen::Vector2d expected = (p - ref.point) / ref.distance * (q.signed_distance > 0 ? 1.0 : -1.0);
      EXPECT_NEAR((q.normal - expected).norm(), 0.0, 1e-6);
    }
    // Tangent points along the contour's direction of travel (-y for the built-ins).
    EXPECT_LT(q.tangent.x(), 0.0);
  }
}

TEST(SimContour, SinusoidShapeAndMean) {
  psdtrace::SinusoidContourOptions options;
  const Contour contour = Contour::sinusoid(options);
  const RowMatrixX2d points = points_of(contour);
  EXPECT_EQ(contour.segment_count(), 400u);
  EXPECT_DOUBLE_EQ(points(0, 0), 0.11);
  EXPECT_DOUBLE_EQ(points(points.rows() - 1, 0), -0.11);
  EXPECT_NEAR(points.col(1).mean(), 0.0, 1e-12);
  EXPECT_NEAR(points.col(1).maxCoeff(), 0.02, 1e-6);
  for (Eigen::Index i = 0; i < points.rows(); ++i)
    EXPECT_NEAR(points(i, 1), 0.02 * std::sin(2 * M_PI * points(i, 0) / (0.2 / 1.5)), 1e-15);
  EXPECT_EQ(contour.direction(), -1);
}

TEST(SimContour, Step90ExactCornersAndMeanHeight) {
  const Contour contour = Contour::step90();
  const RowMatrixX2d points = points_of(contour);
  ASSERT_EQ(points.rows(), 6);
  const double floor = -0.03 * 0.08 / 0.22;
  EXPECT_NEAR(points(0, 1), floor, 1e-15);
  EXPECT_NEAR(points(2, 1) - points(1, 1), 0.03, 1e-15);  // vertical wall
  EXPECT_DOUBLE_EQ(points(1, 0), points(2, 0));
  // Mean height over the span (area / width) is 0.
  double area = 0.0;
  for (Eigen::Index i = 0; i + 1 < points.rows(); ++i)
    area += (points(i, 0) - points(i + 1, 0)) * 0.5 * (points(i, 1) + points(i + 1, 1));
  EXPECT_NEAR(area / 0.22, 0.0, 1e-15);
  // Inside the workspace.
  EXPECT_LE(points.col(1).cwiseAbs().maxCoeff(), 0.05);
  EXPECT_LE(points.col(0).cwiseAbs().maxCoeff(), 0.12);
}

TEST(SimContour, Step90BruteForceAndCornerNormals) {
  const Contour contour = Contour::step90();
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> ys(-0.13, 0.13), zs(-0.07, 0.07);
  for (int trial = 0; trial < 3000; ++trial) {
    const Eigen::Vector2d p(ys(rng), zs(rng));
    const ContourQuery q = contour.closest(p);
    const Brute ref = brute_force(points_of(contour), p);
    ASSERT_NEAR(std::abs(q.signed_distance), ref.distance, 1e-12);
    ASSERT_NEAR((q.closest_point - ref.point).norm(), 0.0, 1e-12);
  }
  // Convex corner at the top right (y = 0.04, z = top): the point diagonally outside
  // sees the vertex and a 45 degree normal.
  const double top = 0.03 - 0.03 * 0.08 / 0.22;
  const Eigen::Vector2d corner(0.04, top);
  const ContourQuery q = contour.closest(corner + Eigen::Vector2d(0.003, 0.003));
  EXPECT_TRUE(q.at_vertex);
  EXPECT_NEAR((q.closest_point - corner).norm(), 0.0, 1e-15);
  EXPECT_NEAR(q.signed_distance, 0.003 * std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(q.normal.x(), std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(q.normal.y(), std::sqrt(0.5), 1e-12);
  // Inside the block near that corner: negative.
  EXPECT_LT(contour.signed_distance(corner + Eigen::Vector2d(-0.002, -0.001)), 0.0);
  // Beside the wall, in free space: positive, normal +y.
  const ContourQuery wall = contour.closest(Eigen::Vector2d(0.045, 0.0));
  EXPECT_NEAR(wall.signed_distance, 0.005, 1e-15);
  EXPECT_NEAR(wall.normal.x(), 1.0, 1e-15);
}

TEST(SimContour, ClosestWithinAndTouching) {
  const Contour contour = Contour::step90();
  ContourQuery q;
  EXPECT_FALSE(contour.closest_within(Eigen::Vector2d(0.0, 0.05), 0.01, q));
  EXPECT_TRUE(contour.closest_within(Eigen::Vector2d(0.0, 0.05), 0.04, q));
  // In the concave corner at the foot of the right wall a disc touches floor and wall.
  const double floor = -0.03 * 0.08 / 0.22;
  std::array<ContourQuery, 4> touches;
  const std::size_t n = contour.touching(Eigen::Vector2d(0.044, floor + 0.0045), 0.005, touches.data(), 4);
  ASSERT_EQ(n, 2u);
  EXPECT_NEAR(touches[0].signed_distance, 0.004, 1e-15);  // the wall is deeper
  EXPECT_NEAR(touches[0].normal.x(), 1.0, 1e-15);
  EXPECT_NEAR(touches[1].signed_distance, 0.0045, 1e-15);
  EXPECT_NEAR(touches[1].normal.y(), 1.0, 1e-15);
  // On a smooth stretch of the sinusoid: exactly one, equal to the closest point.
  const Contour sinusoid = Contour::sinusoid();
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> ys(-0.1, 0.1), dz(0.0, 0.0049);
  for (int trial = 0; trial < 500; ++trial) {
    const double y = ys(rng);
    const Eigen::Vector2d p(y, 0.02 * std::sin(2 * M_PI * y / (0.2 / 1.5)) + dz(rng));
    const std::size_t count = sinusoid.touching(p, 0.005, touches.data(), 4);
    ASSERT_EQ(count, 1u) << p.transpose();
    EXPECT_NEAR(touches[0].signed_distance, sinusoid.signed_distance(p), 1e-15);
  }
  // Below the surface near a crest both flanks are local minima; only the way out counts.
  const Eigen::Vector2d inside(0.028241889611241716, 0.015573388408930858);
  ASSERT_EQ(sinusoid.touching(inside, 0.005, touches.data(), 4), 1u);
  EXPECT_LT(touches[0].signed_distance, 0.0);
  EXPECT_NEAR(touches[0].signed_distance, sinusoid.signed_distance(inside), 1e-15);
}

TEST(SimContour, PointAtFollowsArcLength) {
  const Contour contour = Contour::sinusoid();
  for (double s : {0.0, 0.01, 0.1, contour.length() * 0.5, contour.length()}) {
    const Eigen::Vector2d p = contour.point_at(s);
    EXPECT_NEAR(contour.closest(p).arc_length, s, 1e-9);
    EXPECT_NEAR(contour.signed_distance(p), 0.0, 1e-12);
  }
}

TEST(SimContour, RunningTowardsPlusYKeepsFreeSpaceAbove) {
  RowMatrixX2d points(3, 2);
  points << -0.1, 0.0, 0.0, 0.01, 0.1, 0.0;
  const Contour contour(points);
  EXPECT_EQ(contour.direction(), 1);
  EXPECT_GT(contour.signed_distance(Eigen::Vector2d(0.0, 0.05)), 0.0);
  EXPECT_LT(contour.signed_distance(Eigen::Vector2d(0.0, -0.05)), 0.0);
  EXPECT_GT(contour.tangent(Eigen::Vector2d(0.05, 0.05)).x(), 0.0);
}

TEST(SimContour, BadPointsAreRejected) {
  RowMatrixX2d one(1, 2);
  one << 0.0, 0.0;
  EXPECT_THROW(Contour{one}, psdtrace::InvalidArgument);
  RowMatrixX2d repeated(3, 2);
  repeated << 0.1, 0.0, 0.1, 0.0, -0.1, 0.0;
  try {
    Contour{repeated};
    FAIL();
  } catch (const psdtrace::InvalidArgument& error) {
    EXPECT_NE(std::string(error.what()).find("rows 0 and 1"), std::string::npos);
  }
  RowMatrixX2d vertical(2, 2);
  vertical << 0.0, 0.0, 0.0, 0.1;
  EXPECT_THROW(Contour{vertical}, psdtrace::InvalidArgument);
  psdtrace::SinusoidContourOptions sinusoid;
  sinusoid.amplitude = 0.06;
  EXPECT_THROW(Contour::sinusoid(sinusoid), psdtrace::InvalidArgument);
  psdtrace::Step90ContourOptions step;
  step.block_width = 0.3;
  EXPECT_THROW(Contour::step90(step), psdtrace::InvalidArgument);
}

TEST(SimContour, RandomPolylinesTouchingAgreesWithClosest) {
  // Random height profiles with coarse and fine segments, points anywhere near them: the
  // deepest touching contact is the closest point, and nothing is reported beyond the radius.
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int shape = 0; shape < 20; ++shape) {
    const int n = 5 + static_cast<int>(unit(rng) * 300);
    RowMatrixX2d points(n, 2);
    double z = 0.0;
    for (int i = 0; i < n; ++i) {
      points(i, 0) = 0.11 - 0.22 * i / (n - 1);
      z = std::clamp(z + (unit(rng) - 0.5) * 0.02, -0.04, 0.04);
      points(i, 1) = z;
    }
    const Contour contour(points);
    for (int trial = 0; trial < 300; ++trial) {
      const Eigen::Vector2d p(-0.12 + 0.24 * unit(rng), -0.06 + 0.12 * unit(rng));
      const double radius = 0.001 + 0.01 * unit(rng);
      std::array<ContourQuery, 4> touches;
      const std::size_t count = contour.touching(p, radius, touches.data(), touches.size());
      const ContourQuery closest = contour.closest(p);
      const Brute ref = brute_force(points, p);
      ASSERT_NEAR(std::abs(closest.signed_distance), ref.distance, 1e-12);
      if (ref.distance < radius * (1 - 1e-9)) {
        ASSERT_GE(count, 1u);
        EXPECT_NEAR(std::abs(touches[0].signed_distance), ref.distance, 1e-12);
      } else if (ref.distance > radius * (1 + 1e-9)) {
        EXPECT_EQ(count, 0u);
      }
      for (std::size_t k = 0; k < count; ++k) {
        EXPECT_LT(std::abs(touches[k].signed_distance), radius);
        EXPECT_NEAR(touches[k].normal.norm(), 1.0, 1e-12);
      }
    }
  }
}

TEST(SimContour, CachedTouchingEqualsPlainTouchingAlongRandomWalks) {
  // A disc wandering in small and large steps over random profiles, the sinusoid and the step:
  // the cached query gives exactly (bit for bit) the plain query's contacts, and it gathers
  // candidates far less often than it is asked.
  std::mt19937_64 rng(33);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<Contour> contours{Contour::sinusoid(), Contour::step90()};
  for (int shape = 0; shape < 6; ++shape) {
    const int n = 5 + static_cast<int>(unit(rng) * 300);
    RowMatrixX2d points(n, 2);
    double z = 0.0;
    for (int i = 0; i < n; ++i) {
      points(i, 0) = 0.11 - 0.22 * i / (n - 1);
      z = std::clamp(z + (unit(rng) - 0.5) * 0.02, -0.04, 0.04);
      points(i, 1) = z;
    }
    contours.emplace_back(points);
  }
  std::size_t queries = 0, gathered = 0, contacts = 0;
  for (const Contour& contour : contours) {
    for (double radius : {0.002, 0.005, 0.012}) {
      psdtrace::TouchCache cache;
      Eigen::Vector2d p(-0.1 + 0.2 * unit(rng), 0.0);
      p.y() = contour.closest(p).closest_point.y() + radius * (0.5 + unit(rng));
      for (int step = 0; step < 3000; ++step) {
        // mostly sub-micrometre steps (a physics substep), now and then a jump
        const double scale = unit(rng) < 0.01 ? 0.02 : 2e-6;
        p += scale * Eigen::Vector2d(normal(rng), normal(rng));
        p.x() = std::clamp(p.x(), -0.13, 0.13);
        p.y() = std::clamp(p.y(), -0.07, 0.07);
        std::array<ContourQuery, 4> plain, cached;
        const std::size_t a = contour.touching(p, radius, plain.data(), plain.size());
        const std::size_t b = contour.touching(p, radius, cached.data(), cached.size(), cache);
        ASSERT_EQ(a, b) << "step " << step;
        for (std::size_t k = 0; k < a; ++k) {
          ASSERT_EQ(plain[k].segment, cached[k].segment);
          ASSERT_EQ(plain[k].signed_distance, cached[k].signed_distance);
          ASSERT_EQ(plain[k].closest_point, cached[k].closest_point);
          ASSERT_EQ(plain[k].normal, cached[k].normal);
          ASSERT_EQ(plain[k].arc_length, cached[k].arc_length);
          ASSERT_EQ(plain[k].at_vertex, cached[k].at_vertex);
        }
        contacts += a;
        ++queries;
      }
      gathered += cache.gathered;
      // a bad point is no contact either way
      std::array<ContourQuery, 4> none;
      EXPECT_EQ(contour.touching(Eigen::Vector2d(std::nan(""), 0.0), radius, none.data(), 4, cache), 0u);
      EXPECT_EQ(contour.touching(p, -1.0, none.data(), 4, cache), 0u);
    }
  }
  EXPECT_GT(contacts, queries / 10);      // the walks do touch
  EXPECT_LT(gathered * 5, queries);       // and the cache is reused
}
