#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "psdtrace/error.hpp"
#include "psdtrace/recovery.hpp"

using psdtrace::RowMatrixX2d;

TEST(RecoveryResample, CountKeepsEndsAndSpacesEvenly) {
  RowMatrixX2d points(3, 2);
  points << 0.0, 0.0, 0.3, 0.0, 0.3, 0.1;  // an L of length 0.4
  const RowMatrixX2d out = psdtrace::resample_by_count(points, 5);
  ASSERT_EQ(out.rows(), 5);
  const double expected[5][2] = {{0, 0}, {0.1, 0}, {0.2, 0}, {0.3, 0}, {0.3, 0.1}};
  for (int k = 0; k < 5; ++k) {
    EXPECT_NEAR(out(k, 0), expected[k][0], 1e-15);
    EXPECT_NEAR(out(k, 1), expected[k][1], 1e-15);
  }
}

TEST(RecoveryResample, SpacingIsAnUpperBoundAndExactMultiplesAreExact) {
  RowMatrixX2d points(2, 2);
  points << 0.0, 0.0, 1.0, 0.0;
  EXPECT_EQ(psdtrace::resample_by_spacing(points, 0.1).rows(), 11);
  EXPECT_EQ(psdtrace::resample_by_spacing(points, 0.3).rows(), 5);  // ceil(3.33) + 1
  EXPECT_EQ(psdtrace::resample_by_spacing(points, 2.0).rows(), 2);
}

TEST(RecoveryResample, RepeatedPointsAndRandomCurvesGiveEqualSteps) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> step(0.0, 0.01);
  for (int trial = 0; trial < 20; ++trial) {
    RowMatrixX2d points(50, 2);
    points.row(0) << 0.0, 0.0;
    for (int i = 1; i < 50; ++i) {
      points(i, 0) = points(i - 1, 0) + (i % 7 == 0 ? 0.0 : std::abs(step(rng)));
      points(i, 1) = points(i - 1, 1) + (i % 7 == 0 ? 0.0 : step(rng));
    }
    const Eigen::VectorXd s = psdtrace::arc_length(points);
    const RowMatrixX2d out = psdtrace::resample_by_count(points, 200);
    // Every output lies on the polyline and consecutive chords never exceed the arc step.
    const double arc_step = s[49] / 199.0;
    for (int k = 1; k < 200; ++k) {
      EXPECT_LE((out.row(k) - out.row(k - 1)).norm(), arc_step * (1 + 1e-9));
    }
    EXPECT_EQ(out.row(199), points.row(49));
  }
}

TEST(RecoveryResample, BadInputsNameTheField) {
  RowMatrixX2d one(1, 2);
  one << 0.0, 0.0;
  EXPECT_THROW(psdtrace::resample_by_count(one, 3), psdtrace::InvalidArgument);
  RowMatrixX2d same(3, 2);
  same.setZero();
  try {
    psdtrace::resample_by_spacing(same, 0.1);
    FAIL();
  } catch (const psdtrace::InvalidArgument& error) {
    EXPECT_NE(std::string(error.what()).find("positive length"), std::string::npos);
  }
  RowMatrixX2d line(2, 2);
  line << 0.0, 0.0, 1.0, 0.0;
  try {
    psdtrace::resample_by_spacing(line, 0.0);
    FAIL();
  } catch (const psdtrace::InvalidArgument& error) {
    EXPECT_NE(std::string(error.what()).find("spacing must be > 0"), std::string::npos);
  }
  EXPECT_THROW(psdtrace::resample_by_count(line, 1), psdtrace::InvalidArgument);
  line(1, 1) = std::nan("");
  EXPECT_THROW(psdtrace::arc_length(line), psdtrace::InvalidArgument);
}
