#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "psdtrace/error.hpp"
#include "psdtrace/metrics.hpp"

using psdtrace::RowMatrixX2d;

namespace {

RowMatrixX2d sinusoid(double y0, double y1, int n) {
  RowMatrixX2d points(n, 2);
  for (int i = 0; i < n; ++i) {
    const double y = y0 + (y1 - y0) * i / (n - 1.0);
    points.row(i) << y, 0.02 * std::sin(2 * M_PI * y / 0.133);
  }
  return points;
}

}  // namespace

TEST(MetricsTranslation, RecoversAShiftOfAPartOfTheCurve) {
  const RowMatrixX2d truth = sinusoid(-0.11, 0.11, 4000);
  const psdtrace::PolylineIndex index(truth);
  // The part y in [-0.08, 0.08] of the truth, shifted by (-25 mm, +1 mm), with small noise.
  RowMatrixX2d part = sinusoid(-0.08, 0.08, 1500);
  std::mt19937_64 rng(4);
  std::normal_distribution<double> noise(0.0, 2e-4);
  for (Eigen::Index i = 0; i < part.rows(); ++i) part.row(i) += Eigen::RowVector2d(-0.025 + noise(rng), 0.001 + noise(rng));
  const auto fit = psdtrace::fit_translation(part, index);
  EXPECT_TRUE(fit.converged);
  EXPECT_NEAR(fit.translation[0], 0.025, 2e-4);
  EXPECT_NEAR(fit.translation[1], -0.001, 2e-4);
  EXPECT_LT(fit.rms_after, 4e-4);  // the noise is what is left
  const auto y_only = psdtrace::fit_translation(part, index, false);
  EXPECT_EQ(y_only.translation[1], 0.0);
  EXPECT_NEAR(y_only.translation[0], 0.025, 1e-3);
}

TEST(MetricsTranslation, AContourOnTheTruthStaysPut) {
  const RowMatrixX2d truth = sinusoid(-0.1, 0.1, 500);
  const auto fit = psdtrace::fit_translation(truth, psdtrace::PolylineIndex(truth));
  EXPECT_TRUE(fit.converged);
  EXPECT_EQ(fit.iterations, 1);
  EXPECT_LT(fit.translation.norm(), 1e-12);
  EXPECT_LT(fit.max_after, 1e-12);
}

TEST(MetricsTranslation, BadInput) {
  const RowMatrixX2d truth = sinusoid(-0.1, 0.1, 50);
  const psdtrace::PolylineIndex index(truth);
  EXPECT_THROW(psdtrace::fit_translation(RowMatrixX2d(0, 2), index), psdtrace::InvalidArgument);
  RowMatrixX2d bad = truth;
  bad(3, 1) = std::nan("");
  EXPECT_THROW(psdtrace::fit_translation(bad, index), psdtrace::InvalidArgument);
  EXPECT_THROW(psdtrace::fit_translation(truth, index, true, 0), psdtrace::InvalidArgument);
}
