#include <cmath>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "psdtrace/calibration.hpp"
#include "psdtrace/error.hpp"

namespace psdtrace {
namespace {

// A lens-like distortion: robot position = affine + radial/tangential cubic terms of (u, v).
void true_map(double u, double v, double& y, double& z) {
  y = 0.01 + 8.0 * u + 0.3 * v + 40.0 * u * u - 25.0 * u * v + 900.0 * u * u * u + 600.0 * u * v * v;
  z = -0.02 + 0.2 * u + 7.5 * v + 30.0 * v * v + 15.0 * u * u + 700.0 * v * v * v + 650.0 * u * u * v;
}

struct Data {
  RowMatrixX2d uv, yz;
};

Data make_data(int count, double noise, std::uint64_t seed) {
  std::mt19937_64 random(seed);
  std::uniform_real_distribution<double> position(-0.006, 0.006);
  std::normal_distribution<double> gaussian(0.0, noise > 0.0 ? noise : 1.0);
  Data data{RowMatrixX2d(count, 2), RowMatrixX2d(count, 2)};
  for (int i = 0; i < count; ++i) {
    data.uv(i, 0) = position(random);
    data.uv(i, 1) = position(random);
    true_map(data.uv(i, 0), data.uv(i, 1), data.yz(i, 0), data.yz(i, 1));
    if (noise > 0.0) {
      data.yz(i, 0) += gaussian(random);
      data.yz(i, 1) += gaussian(random);
    }
  }
  return data;
}

double max_error_against_truth(const CubicMap& map, std::uint64_t seed) {
  const Data probe = make_data(500, 0.0, seed);
  RowMatrixX2d predicted(probe.uv.rows(), 2);
  EXPECT_TRUE(map.evaluate(probe.uv, predicted));
  return (predicted - probe.yz).rowwise().norm().maxCoeff();
}

FitOptions no_prune(FitLoss loss) {
  FitOptions options;
  options.loss = loss;
  options.prune = false;
  return options;
}

TEST(Calibration, NoiseFreeCubicIsRecoveredExactly) {
  const Data data = make_data(200, 0.0, 1);
  for (FitLoss loss : {FitLoss::linear, FitLoss::huber, FitLoss::cauchy}) {
    const FitResult result = CubicMapFitter(no_prune(loss)).fit(data.uv, data.yz);
    EXPECT_LT(max_error_against_truth(result.map, 2), 1e-12);
    EXPECT_LT(result.report.rms_residual, 1e-12);
    EXPECT_EQ(result.report.kept_terms, 20);
    EXPECT_EQ(result.report.training_points, 200);
    EXPECT_TRUE(std::isnan(result.report.holdout_rms_residual));
  }
}

TEST(Calibration, BatchEvaluationMatchesPointEvaluationAndChecksSizes) {
  const Data data = make_data(100, 1e-5, 3);
  const CubicMap map = CubicMapFitter(no_prune(FitLoss::huber)).fit(data.uv, data.yz).map;
  RowMatrixX2d batch(100, 2);
  ASSERT_TRUE(map.evaluate(data.uv, batch));
  for (int i = 0; i < 100; ++i) {
    double y, z;
    map.evaluate(data.uv(i, 0), data.uv(i, 1), y, z);
    EXPECT_EQ(batch(i, 0), y);
    EXPECT_EQ(batch(i, 1), z);
  }
  RowMatrixX2d wrong(99, 2);
  EXPECT_FALSE(map.evaluate(data.uv, wrong));
}

TEST(Calibration, RobustLossIgnoresGrossOutliers) {
  Data data = make_data(600, 2e-5, 4);
  for (int i = 0; i < 600; i += 60) data.yz(i, i % 120 == 0 ? 0 : 1) += 0.005;  // 10 points, 5 mm off
  const double linear = max_error_against_truth(CubicMapFitter(no_prune(FitLoss::linear)).fit(data.uv, data.yz).map, 5);
  FitOptions huber = no_prune(FitLoss::huber);
  huber.loss_scale = 4e-5;
  FitOptions cauchy = no_prune(FitLoss::cauchy);
  cauchy.loss_scale = 4e-5;
  const double robust_huber = max_error_against_truth(CubicMapFitter(huber).fit(data.uv, data.yz).map, 5);
  const double robust_cauchy = max_error_against_truth(CubicMapFitter(cauchy).fit(data.uv, data.yz).map, 5);
  EXPECT_GT(linear, 2e-4);
  EXPECT_LT(robust_huber, 3e-5);
  EXPECT_LT(robust_cauchy, 2e-5);
}

TEST(Calibration, PruningDropsAbsentTermsAndKeepsHeldOutError) {
  const Data data = make_data(1000, 1e-5, 6);
  const FitResult result = CubicMapFitter(FitOptions{}).fit(data.uv, data.yz);
  const FitReport& report = result.report;
  // The truth has 7 terms per output: at least some of the 6 absent ones must go.
  EXPECT_GE(report.pruned.size(), 3u);
  EXPECT_EQ(report.kept_terms, 20 - static_cast<int>(report.pruned.size()));
  EXPECT_LE(report.holdout_error, report.prune_limit);
  EXPECT_NEAR(report.prune_limit, 1.05 * report.holdout_error_full + 1e-9, 1e-15);
  EXPECT_EQ(report.holdout_points, 200);
  EXPECT_EQ(report.training_points, 800);
  for (const PrunedTerm& term : report.pruned) {
    const CubicMask& kept = term.output == 0 ? report.kept_y : report.kept_z;
    EXPECT_FALSE(kept[term.term]);
    const CubicCoefficients& c = term.output == 0 ? result.map.coefficients_y() : result.map.coefficients_z();
    EXPECT_EQ(c[term.term], 0.0);
  }
  // Terms of the truth are never dropped.
  for (int k : {0, 1, 2, 3, 4, 6, 8}) EXPECT_TRUE(report.kept_y[k]) << cubic_term_name(k);
  for (int k : {0, 1, 2, 5, 3, 9, 7}) EXPECT_TRUE(report.kept_z[k]) << cubic_term_name(k);
  EXPECT_LT(max_error_against_truth(result.map, 7), 5e-6);
}

TEST(Calibration, BadInputGivesClearErrors) {
  const Data data = make_data(50, 0.0, 8);
  const CubicMapFitter fitter(no_prune(FitLoss::huber));
  try {
    fitter.fit(data.uv.topRows(9), data.yz.topRows(9));
    FAIL();
  } catch (const InvalidArgument& error) {
    EXPECT_NE(std::string(error.what()).find("at least 10 fit points"), std::string::npos) << error.what();
  }
  RowMatrixX2d nan_uv = data.uv;
  nan_uv(7, 1) = std::nan("");
  try {
    fitter.fit(nan_uv, data.yz);
    FAIL();
  } catch (const InvalidArgument& error) {
    EXPECT_NE(std::string(error.what()).find("uv must be finite (row 7"), std::string::npos) << error.what();
  }
  RowMatrixX2d collinear = data.uv;
  collinear.col(1) = 0.5 * collinear.col(0).array() + 0.001;
  try {
    fitter.fit(collinear, data.yz);
    FAIL();
  } catch (const InvalidArgument& error) {
    EXPECT_NE(std::string(error.what()).find("degenerate"), std::string::npos) << error.what();
  }
  EXPECT_THROW(fitter.fit(data.uv, data.yz.topRows(49)), InvalidArgument);
}

TEST(Calibration, OptionsAreValidatedNamingTheField) {
  FitOptions options;
  options.loss_scale = 0.0;
  try {
    CubicMapFitter fitter(options);
    FAIL();
  } catch (const InvalidArgument& error) {
    EXPECT_EQ(std::string(error.what()), "loss_scale must be > 0 and finite (got 0)");
  }
  options = FitOptions{};
  options.mask_z.fill(false);
  EXPECT_THROW(CubicMapFitter{options}, InvalidArgument);
  options = FitOptions{};
  options.holdout_fraction = 1.0;
  EXPECT_THROW(CubicMapFitter{options}, InvalidArgument);
}

TEST(Calibration, MapConstructorRejectsInconsistentCoefficients) {
  CubicCoefficients c{};
  c[3] = 1.0;
  CubicMask mask;
  mask.fill(true);
  CubicMask dropped = mask;
  dropped[3] = false;
  EXPECT_NO_THROW(CubicMap(c, c, mask, mask, CubicNormalization{}));
  EXPECT_THROW(CubicMap(c, c, dropped, mask, CubicNormalization{}), InvalidArgument);
  CubicNormalization bad;
  bad.scale_v = 0.0;
  EXPECT_THROW(CubicMap(c, c, mask, mask, bad), InvalidArgument);
}

}  // namespace
}  // namespace psdtrace

namespace psdtrace {
namespace {

TEST(Calibration, BlockSizeAndThreadsGiveTheSameMinimum) {
  Data data = make_data(700, 3e-5, 21);
  for (int i = 0; i < 700; i += 50) data.yz(i, 1) -= 0.004;
  for (FitLoss loss : {FitLoss::linear, FitLoss::huber, FitLoss::cauchy}) {
    FitOptions options = no_prune(loss);
    options.loss_scale = 5e-5;
    options.function_tolerance = options.parameter_tolerance = 1e-13;
    const FitResult reference = CubicMapFitter(options).fit(data.uv, data.yz);
    for (int per_block : {1, 7, 64, 1000}) {
      options.points_per_block = per_block;
      options.threads = 1;
      const FitResult other = CubicMapFitter(options).fit(data.uv, data.yz);
      // Different paths to the same minimum, stopped by the tolerances: within 1 nm.
      for (int k = 0; k < cubic_term_count; ++k) {
        EXPECT_NEAR(other.map.coefficients_y()[k], reference.map.coefficients_y()[k], 1e-9) << per_block;
        EXPECT_NEAR(other.map.coefficients_z()[k], reference.map.coefficients_z()[k], 1e-9) << per_block;
      }
      EXPECT_NEAR(other.report.final_cost, reference.report.final_cost, 1e-9 * reference.report.final_cost);
      // Solving y and z side by side changes nothing.
      options.threads = 2;
      const FitResult threaded = CubicMapFitter(options).fit(data.uv, data.yz);
      EXPECT_EQ(threaded.map.coefficients_y(), other.map.coefficients_y());
      EXPECT_EQ(threaded.map.coefficients_z(), other.map.coefficients_z());
    }
  }
}

TEST(Calibration, WeightsActLikeRepeatedPointsForTheLinearLoss) {
  // Weight 2 on every point of a subset == that subset listed twice (linear loss).
  const Data data = make_data(300, 2e-5, 22);
  Eigen::VectorXd weights = Eigen::VectorXd::Ones(300);
  RowMatrixX2d uv_twice(400, 2), yz_twice(400, 2);
  uv_twice << data.uv, data.uv.topRows(100);
  yz_twice << data.yz, data.yz.topRows(100);
  weights.head(100).setConstant(2.0);
  const FitOptions options = no_prune(FitLoss::linear);
  const RowMatrixX2d none(0, 2);
  const FitResult weighted = CubicMapFitter(options).fit(data.uv, data.yz, weights, none, none);
  const FitResult repeated = CubicMapFitter(options).fit(uv_twice, yz_twice);
  RowMatrixX2d a(300, 2), b(300, 2);
  weighted.map.evaluate(data.uv, a);
  repeated.map.evaluate(data.uv, b);
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Calibration, FitsAreDeterministic) {
  const Data data = make_data(400, 2e-5, 23);
  const FitResult first = CubicMapFitter(FitOptions{}).fit(data.uv, data.yz);
  const FitResult second = CubicMapFitter(FitOptions{}).fit(data.uv, data.yz);
  EXPECT_EQ(first.map.coefficients_y(), second.map.coefficients_y());
  EXPECT_EQ(first.map.coefficients_z(), second.map.coefficients_z());
  EXPECT_EQ(first.report.pruned.size(), second.report.pruned.size());
}

}  // namespace
}  // namespace psdtrace
