// Reliability checks at the C++ boundary (issue 12): non-finite input refused where it would
// pass NaN on, options that contradict each other refused naming the key that is wrong, and a
// gross held-out outlier set aside by the calibration's pruning.
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "psdtrace/calibration.hpp"
#include "psdtrace/error.hpp"
#include "psdtrace/psd.hpp"
#include "psdtrace/sim/closed_loop.hpp"
#include "psdtrace/sim/contour.hpp"
#include "psdtrace/sim/plant.hpp"

namespace psdtrace {
namespace {

constexpr double inf = std::numeric_limits<double>::infinity();
constexpr double nan = std::numeric_limits<double>::quiet_NaN();

std::string message_of(const std::function<void()>& call) {
  try {
    call();
  } catch (const InvalidArgument& error) {
    return error.what();
  }
  return "";
}

TEST(Reliability, PositionFromCurrentsRefusesNonFiniteCurrents) {
  for (const double bad : {inf, -inf, nan}) {
    double u = 0.0, v = 0.0;
    EXPECT_FALSE(position_from_currents({{bad, 0.0, 1.0, 1.0}}, 0.01, 0.01, PsdFormula::duo_lateral, u, v));
    EXPECT_FALSE(position_from_currents({{1.0, 1.0, 1.0, bad}}, 0.01, 0.01, PsdFormula::pin_cushion, u, v));
    RowMatrixX4d currents = RowMatrixX4d::Ones(4, 4);
    currents(2, 0) = bad;
    RowMatrixX2d positions(4, 2);
    const std::string message = message_of(
        [&] { position_from_currents(currents, 0.01, 0.01, PsdFormula::tetra_lateral, positions); });
    EXPECT_NE(message.find("currents row 2 must be finite"), std::string::npos) << message;
  }
}

TEST(Reliability, PsdChainRefusesNonFiniteFloatFramesAndConsumesNothing) {
  PsdChain chain{PsdChainOptions{}};
  std::vector<float> raw(4 * 300, 1.0f);
  raw[4 * 123 + 3] = std::numeric_limits<float>::quiet_NaN();
  PsdSamples out;
  const std::string message = message_of([&] { chain.process(raw.data(), 300, out); });
  EXPECT_NE(message.find("raw row 123 channel 3 must be finite"), std::string::npos) << message;
  EXPECT_EQ(chain.samples_seen(), 0);
  std::vector<double> raw_d(4 * 10, 1.0);
  raw_d[0] = inf;
  EXPECT_NE(message_of([&] { chain.process(raw_d.data(), 10, out); }).find("raw row 0"), std::string::npos);
}

TEST(Reliability, ControlRateAbovePhysicsRateBlamesControlRate) {
  PlantOptions options = PlantOptions::preset("paper");
  options.control_rate = 1.0e9;
  const std::string message = message_of([&] { validate(options); });
  EXPECT_EQ(message.rfind("control_rate must be <= physics_rate", 0), 0u) << message;
}

TEST(Reliability, StartBeyondTheEndOfTravelIsRefused) {
  const PlantOptions plant = PlantOptions::preset("paper");
  FollowerOptions follower;
  follower.control_period = 1.0 / plant.control_rate;
  for (const int direction : {-1, +1}) {
    follower.travel_direction = direction;
    follower.end_y = 0.0;
    ClosedLoopOptions loop;
    loop.start_y = 0.0;  // zero length
    const std::string message = message_of([&] { ClosedLoop(plant, Contour::sinusoid(), follower, loop); });
    EXPECT_EQ(message.rfind("start_y must be", 0), 0u) << message;
    EXPECT_NE(message.find("end_y"), std::string::npos) << message;
    loop.start_y = -0.05 * direction;  // travelling toward end_y: accepted
    EXPECT_EQ(message_of([&] { ClosedLoop(plant, Contour::sinusoid(), follower, loop); }), "");
  }
}

void true_map(double u, double v, double& y, double& z) {
  y = 0.01 + 8.0 * u + 0.3 * v + 40.0 * u * u - 25.0 * u * v + 900.0 * u * u * u + 600.0 * u * v * v;
  z = -0.02 + 0.2 * u + 7.5 * v + 30.0 * v * v + 15.0 * u * u + 700.0 * v * v * v + 650.0 * u * u * v;
}

void make_points(int count, std::uint64_t seed, RowMatrixX2d& uv, RowMatrixX2d& yz) {
  std::mt19937_64 random(seed);
  std::uniform_real_distribution<double> position(-0.006, 0.006);
  std::normal_distribution<double> noise(0.0, 1.0e-5);
  uv.resize(count, 2);
  yz.resize(count, 2);
  for (int i = 0; i < count; ++i) {
    uv(i, 0) = position(random);
    uv(i, 1) = position(random);
    true_map(uv(i, 0), uv(i, 1), yz(i, 0), yz(i, 1));
    yz(i, 0) += noise(random);
    yz(i, 1) += noise(random);
  }
}

TEST(Reliability, OneGrossHeldOutOutlierIsSetAsideAndDoesNotChangeTheKeptTerms) {
  for (const std::uint64_t seed : {11u, 12u, 13u}) {
    RowMatrixX2d uv, yz, held_uv, held_yz;
    make_points(600, seed, uv, yz);
    make_points(150, seed + 100, held_uv, held_yz);
    FitOptions options;
    options.loss = FitLoss::linear;
    const CubicMapFitter fitter(options);
    const FitResult clean = fitter.fit(uv, yz, Eigen::VectorXd(), held_uv, held_yz);
    held_yz(37, 1) += 0.04;  // a 40 mm blunder
    const FitResult robust = fitter.fit(uv, yz, Eigen::VectorXd(), held_uv, held_yz);
    EXPECT_EQ(robust.map.mask_y(), clean.map.mask_y());
    EXPECT_EQ(robust.map.mask_z(), clean.map.mask_z());
    ASSERT_EQ(robust.report.holdout_set_aside.size(), 1u);
    EXPECT_EQ(robust.report.holdout_set_aside[0].index, 37);
    EXPECT_NEAR(robust.report.holdout_set_aside[0].residual, 0.04, 1e-3);
    EXPECT_EQ(robust.report.holdout_points, 150);
    EXPECT_TRUE(clean.report.holdout_set_aside.empty());
  }
}

TEST(Reliability, HoldoutOutlierThresholdIsValidated) {
  FitOptions options;
  for (const double bad : {-1.0, nan, inf}) {
    options.holdout_outlier_threshold = bad;
    EXPECT_NE(message_of([&] { CubicMapFitter{options}; }).find("holdout_outlier_threshold"), std::string::npos);
  }
  options.holdout_outlier_threshold = 0.0;  // off: every held-out point judges the pruning
  EXPECT_EQ(message_of([&] { CubicMapFitter{options}; }), "");
}

}  // namespace
}  // namespace psdtrace
