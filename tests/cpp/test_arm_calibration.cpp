// Arm-carried calibration: the cubic map jointly with one edge offset per joint, the gap widths
// from the other-direction points. Synthetic data through an arm's own kinematics.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "psdtrace/arm_calibration.hpp"
#include "psdtrace/error.hpp"
#include "psdtrace/kinematics.hpp"

namespace psdtrace {
namespace {

// A camera-like sensor map: nearly linear with a little curvature [m -> m].
Eigen::Vector2d sensor_of(const Eigen::Vector2d& p) {
  const Eigen::Vector2d s = p / 30.0;
  return {s[0] + 0.02 * s[1] + 0.3 * s[0] * s[1] + 10.0 * s[0] * s[0] * s[0],
          -0.03 * s[0] + s[1] + 0.2 * s[1] * s[1]};
}

struct Data {
  RowMatrixX2d uv, joints, holdout_uv, holdout_joints;
  RowMatrixX2d true_led;
};

Data make(const Arm& arm, const Eigen::Vector2d& led, const Eigen::Vector2d& plus, const Eigen::Vector2d& minus,
          const Eigen::Vector2d& low, const Eigen::Vector2d& high, double noise, std::uint64_t seed) {
  std::mt19937_64 random(seed);
  std::normal_distribution<double> normal(0.0, noise);
  Data d;
  const int ny = 7, nz = 5;
  d.uv.resize(ny * nz, 2);
  d.joints.resize(ny * nz, 2);
  d.true_led.resize(ny * nz, 2);
  d.holdout_uv.resize((ny - 1) * (nz - 1), 2);
  d.holdout_joints.resize((ny - 1) * (nz - 1), 2);
  int fitted = 0, held = 0;
  for (int iz = 0; iz < nz; ++iz) {
    for (int iy = 0; iy < ny; ++iy) {
      const Eigen::Vector2d q(low[0] + (high[0] - low[0]) * iy / (ny - 1), low[1] + (high[1] - low[1]) * iz / (nz - 1));
      const Eigen::Vector2d p = tool_point_position(arm, q, led);
      const Eigen::Vector2d uv = sensor_of(p);
      d.uv.row(fitted) << uv[0] + normal(random), uv[1] + normal(random);
      d.joints.row(fitted) = (q + plus).transpose();
      d.true_led.row(fitted) = p.transpose();
      ++fitted;
      if (iy < ny - 1 && iz < nz - 1) {
        const Eigen::Vector2d h = q + 0.5 * Eigen::Vector2d((high[0] - low[0]) / (ny - 1), (high[1] - low[1]) / (nz - 1));
        const Eigen::Vector2d hp = sensor_of(tool_point_position(arm, h, led));
        d.holdout_uv.row(held) << hp[0] + normal(random), hp[1] + normal(random);
        d.holdout_joints.row(held) = (h + minus).transpose();
        ++held;
      }
    }
  }
  return d;
}

TEST(ToolPointPosition, IsTheToolCentrePlusTheRotatedOffset) {
  const PanTiltArm arm(PanTiltArmOptions{});
  const Eigen::Vector2d q(0.3, -0.2), offset(0.004, 0.012);
  const double a = arm.tool_angle(q);
  const Eigen::Vector2d expected =
      arm.forward(q) + Eigen::Vector2d(std::cos(a) * offset[0] - std::sin(a) * offset[1],
                                       std::sin(a) * offset[0] + std::cos(a) * offset[1]);
  EXPECT_LT((tool_point_position(arm, q, offset) - expected).norm(), 1e-15);
}

TEST(ArmCalibration, RecoversEdgesAndGapsOnThePanTiltArm) {
  const PanTiltArm arm(PanTiltArmOptions{});
  const Eigen::Vector2d plus(0.06, 0.01), minus(-0.06, -0.01);
  const Data d = make(arm, {0.0, 0.012}, plus, minus, {-0.35, -0.17}, {0.35, 0.17}, 1e-7, 4);  // 3 um in the plane
  ArmFitOptions options;
  const Eigen::VectorXd no_weights;
  const ArmFitResult result = fit_arm_calibration(arm, options, d.uv, d.joints, no_weights, d.holdout_uv, d.holdout_joints);
  EXPECT_NEAR(result.report.gap_width[0], 0.12, 1e-3);
  EXPECT_NEAR(result.report.gap_width[1], 0.02, 5e-4);
  EXPECT_NEAR(result.report.edge_offset[0], 0.06, 1e-3);
  EXPECT_NEAR(result.report.holdout_edge_offset[1], -0.01, 5e-4);
  EXPECT_TRUE(result.report.gaps_converged);
  EXPECT_LT(result.report.map.holdout_rms_residual, 2e-5);
  RowMatrixX2d mapped(d.uv.rows(), 2);
  ASSERT_TRUE(result.map.evaluate(d.uv, mapped));
  EXPECT_LT(std::sqrt((mapped - d.true_led).squaredNorm() / double(d.uv.rows())), 2e-5);
}

TEST(ArmCalibration, WorksWithAnotherArm) {
  Planar2RArmOptions o;
  const Planar2RArm arm(o);
  const Eigen::Vector2d plus(0.02, 0.03), minus(-0.02, -0.03);
  const Data d = make(arm, {0.0, 0.0}, plus, minus, {-0.3, 0.6}, {0.3, 1.2}, 1e-6, 5);
  ArmFitOptions options;
  options.led_offset_z = 0.0;
  const Eigen::VectorXd no_weights;
  const ArmFitResult result = fit_arm_calibration(arm, options, d.uv, d.joints, no_weights, d.holdout_uv, d.holdout_joints);
  EXPECT_NEAR(result.report.gap_width[0], 0.04, 1e-3);
  EXPECT_NEAR(result.report.gap_width[1], 0.06, 1e-3);
}

TEST(ArmCalibration, RejectsBadInput) {
  const PanTiltArm arm(PanTiltArmOptions{});
  const Data d = make(arm, {0.0, 0.012}, {0.01, 0.01}, {-0.01, -0.01}, {-0.3, -0.15}, {0.3, 0.15}, 0.0, 1);
  const Eigen::VectorXd no_weights;
  ArmFitOptions options;
  options.approach_direction = {{1, 2}};
  EXPECT_THROW(fit_arm_calibration(arm, options, d.uv, d.joints, no_weights, d.holdout_uv, d.holdout_joints),
               InvalidArgument);
  options = ArmFitOptions{};
  RowMatrixX2d bad = d.joints;
  bad(2, 0) = std::nan("");
  EXPECT_THROW(fit_arm_calibration(arm, options, d.uv, bad, no_weights, d.holdout_uv, d.holdout_joints), InvalidArgument);
  const RowMatrixX2d none(0, 2);
  EXPECT_THROW(fit_arm_calibration(arm, options, d.uv, d.joints, no_weights, none, none), InvalidArgument);  // prune needs them
}

}  // namespace
}  // namespace psdtrace
