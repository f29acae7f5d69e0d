#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "psdtrace/error.hpp"
#include "psdtrace/sim/force_sensor.hpp"

using psdtrace::ForceSensor;
using psdtrace::ForceSensorOptions;

namespace {
ForceSensorOptions ideal() {
  ForceSensorOptions options;
  options.noise_std = 0.0;
  options.bandwidth = 0.0;
  options.adc_bits = 24;
  return options;
}
}  // namespace

TEST(SimForceSensor, RotatesIntoTheToolFrameAndBack) {
  ForceSensor sensor(ideal());
  const Eigen::Vector2d force(1.5, -2.0);
  for (double angle : {0.0, 0.3, -1.1, M_PI / 2}) {
    std::array<std::int32_t, 2> counts{};
    sensor.measure(force, angle, 1e-3, counts);
    const Eigen::Vector2d measured = sensor.counts_to_force(counts);
    // Independent: the sensor axes are the robot axes turned by +angle.
    const Eigen::Vector2d axis_u(std::cos(angle), std::sin(angle)), axis_v(-std::sin(angle), std::cos(angle));
    EXPECT_NEAR(measured.x(), force.dot(axis_u), 2 * sensor.lsb());
    EXPECT_NEAR(measured.y(), force.dot(axis_v), 2 * sensor.lsb());
    EXPECT_NEAR((ForceSensor::sensor_to_robot(measured, angle) - force).norm(), 0.0, 4 * sensor.lsb());
  }
}

TEST(SimForceSensor, BiasNoiseStatistics) {
  ForceSensorOptions options = ideal();
  options.bias = {{0.1, -0.2}};
  options.noise_std = 0.05;
  options.seed = 42;
  ForceSensor sensor(options);
  const int n = 20000;
  double sum[2] = {0, 0}, sum2[2] = {0, 0};
  for (int i = 0; i < n; ++i) {
    std::array<std::int32_t, 2> counts{};
    sensor.measure(Eigen::Vector2d(0.0, 1.0), 0.0, 1e-3, counts);
    const Eigen::Vector2d f = sensor.counts_to_force(counts);
    for (int a = 0; a < 2; ++a) {
      sum[a] += f[a];
      sum2[a] += f[a] * f[a];
    }
  }
  const double mean0 = sum[0] / n, mean1 = sum[1] / n;
  EXPECT_NEAR(mean0, 0.1, 5 * 0.05 / std::sqrt(n));
  EXPECT_NEAR(mean1, 0.8, 5 * 0.05 / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(sum2[0] / n - mean0 * mean0), 0.05, 0.05 * 0.05);
  EXPECT_NEAR(std::sqrt(sum2[1] / n - mean1 * mean1), 0.05, 0.05 * 0.05);
}

TEST(SimForceSensor, LowPassIsExactFirstOrderStep) {
  ForceSensorOptions options = ideal();
  options.bandwidth = 50.0;
  ForceSensor sensor(options);
  const double dt = 1e-3;
  for (int k = 1; k <= 20; ++k) {
    std::array<std::int32_t, 2> counts{};
    sensor.measure(Eigen::Vector2d(0.0, 2.0), 0.0, dt, counts);
    EXPECT_NEAR(sensor.filtered().y(), 2.0 * (1.0 - std::exp(-2 * M_PI * 50.0 * dt * k)), 1e-12);
  }
}

TEST(SimForceSensor, QuantisationAndSaturation) {
  ForceSensorOptions options = ideal();
  options.adc_bits = 8;
  options.full_scale = 10.0;  // lsb = 10 / 128
  ForceSensor sensor(options);
  EXPECT_DOUBLE_EQ(sensor.lsb(), 10.0 / 128.0);
  std::array<std::int32_t, 2> counts{};
  sensor.measure(Eigen::Vector2d(1.0, -0.03), 0.0, 1e-3, counts);
  EXPECT_EQ(counts[0], static_cast<std::int32_t>(std::lround(1.0 / (10.0 / 128.0))));
  EXPECT_EQ(counts[1], 0);
  sensor.measure(Eigen::Vector2d(50.0, -50.0), 0.0, 1e-3, counts);
  EXPECT_EQ(counts[0], 127);
  EXPECT_EQ(counts[1], -128);
}

TEST(SimForceSensor, SameSeedSameSamples) {
  ForceSensorOptions options;
  options.seed = 7;
  ForceSensor a(options), b(options);
  options.seed = 8;
  ForceSensor c(options);
  int differ = 0;
  for (int i = 0; i < 100; ++i) {
    std::array<std::int32_t, 2> ca{}, cb{}, cc{};
    a.measure(Eigen::Vector2d(0.3, 1.0), 0.1, 1e-3, ca);
    b.measure(Eigen::Vector2d(0.3, 1.0), 0.1, 1e-3, cb);
    c.measure(Eigen::Vector2d(0.3, 1.0), 0.1, 1e-3, cc);
    EXPECT_EQ(ca, cb);
    differ += ca != cc;
  }
  EXPECT_GT(differ, 10);
}

TEST(SimForceSensor, BadOptionsNameTheField) {
  ForceSensorOptions options;
  options.adc_bits = 1;
  EXPECT_THROW(ForceSensor{options}, psdtrace::InvalidArgument);
  options = ForceSensorOptions();
  options.full_scale = 0.0;
  try {
    ForceSensor{options};
    FAIL();
  } catch (const psdtrace::InvalidArgument& error) {
    EXPECT_NE(std::string(error.what()).find("full_scale"), std::string::npos);
  }
}
