#include "psdtrace/sim/force_sensor.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "psdtrace/error.hpp"
#include "psdtrace/kinematics.hpp"
#include "common/detail/constants.hpp"

namespace psdtrace {
namespace {

using detail::kPi;

const ForceSensorOptions& validated(const ForceSensorOptions& options) {
  check::non_negative("noise_std", options.noise_std);
  check::finite("bias", options.bias[0]);
  check::finite("bias", options.bias[1]);
  check::non_negative("bandwidth", options.bandwidth);
  check::at_least("adc_bits", options.adc_bits, 2);
  if (options.adc_bits > 24) check::fail("adc_bits", "<= 24", options.adc_bits);
  check::positive("full_scale", options.full_scale);
  return options;
}
}  // namespace

ForceSensor::ForceSensor(const ForceSensorOptions& options) : options_(validated(options)) {
  const std::int64_t half = std::int64_t{1} << (options_.adc_bits - 1);
  lsb_ = options_.full_scale / static_cast<double>(half);
  code_min_ = -half;
  code_max_ = half - 1;
  reset();
}

void ForceSensor::reset(const Eigen::Vector2d& filtered) noexcept {
  filtered_ = filtered;
  rng_.seed(options_.seed);
  normal_.reset();
}

Eigen::Vector2d ForceSensor::robot_to_sensor(const Eigen::Vector2d& force_robot, double tool_angle) noexcept {
  const double c = std::cos(tool_angle), s = std::sin(tool_angle);
  return {c * force_robot.x() + s * force_robot.y(), -s * force_robot.x() + c * force_robot.y()};
}

Eigen::Vector2d ForceSensor::sensor_to_robot(const Eigen::Vector2d& force_sensor, double tool_angle) noexcept {
  const double c = std::cos(tool_angle), s = std::sin(tool_angle);
  return {c * force_sensor.x() - s * force_sensor.y(), s * force_sensor.x() + c * force_sensor.y()};
}

void ForceSensor::measure(const Eigen::Vector2d& force_robot, double tool_angle, double dt,
                          std::array<std::int32_t, 2>& counts) noexcept {
  const double c = std::cos(tool_angle), s = std::sin(tool_angle);
  measure_with_axes(force_robot, Eigen::Vector2d(c, s), Eigen::Vector2d(-s, c), dt, counts);
}

void ForceSensor::measure_with_axes(const Eigen::Vector2d& force_robot, const Eigen::Vector2d& axis_u,
                                    const Eigen::Vector2d& axis_v, double dt,
                                    std::array<std::int32_t, 2>& counts) noexcept {
  filter_with_axes(force_robot, axis_u, axis_v, dt);
  sample(counts);
}

void ForceSensor::filter_general(const Eigen::Vector2d& force_robot, const Eigen::Vector2d& axis_u,
                                 const Eigen::Vector2d& axis_v, double dt) noexcept {
  const Eigen::Vector2d force_sensor(axis_u.dot(force_robot), axis_v.dot(force_robot));
  if (options_.bandwidth > 0.0) {
    if (dt > 0.0) {
      if (dt != alpha_dt_) {
        alpha_ = -std::expm1(-2.0 * kPi * options_.bandwidth * dt);
        alpha_dt_ = dt;
      }
      filtered_ += alpha_ * (force_sensor - filtered_);
    }
  } else {
    filtered_ = force_sensor;
  }
}

void ForceSensor::sample(std::array<std::int32_t, 2>& counts) noexcept {
  for (int axis = 0; axis < 2; ++axis) {
    const double noise = options_.noise_std > 0.0 ? options_.noise_std * normal_(rng_) : 0.0;
    const double value = filtered_[axis] + options_.bias[static_cast<std::size_t>(axis)] + noise;
    double code = std::nearbyint(value / lsb_);
    if (!(code >= static_cast<double>(code_min_))) code = static_cast<double>(code_min_);  // also NaN
    if (code > static_cast<double>(code_max_)) code = static_cast<double>(code_max_);
    counts[static_cast<std::size_t>(axis)] = static_cast<std::int32_t>(code);
  }
}

void ForceSensor::measure_batch(const Eigen::Ref<const RowMatrixX2d>& forces_robot,
                                const Eigen::Ref<const Eigen::VectorXd>& tool_angles, double dt,
                                Eigen::Ref<RowMatrix<std::int32_t, 2>> counts) {
  const Eigen::Index n = forces_robot.rows();
  if (tool_angles.size() != n || counts.rows() != n) {
    throw InvalidArgument("measure_batch: tool_angles and counts must have as many rows as forces (" +
                          std::to_string(n) + ")");
  }
  check::positive("dt", dt);
  for (Eigen::Index row = 0; row < n; ++row) {
    std::array<std::int32_t, 2> sample{};
    measure(forces_robot.row(row).transpose(), tool_angles(row), dt, sample);
    counts(row, 0) = sample[0];
    counts(row, 1) = sample[1];
  }
}

Eigen::Vector2d ForceSensor::counts_to_force(const std::array<std::int32_t, 2>& counts) const noexcept {
  return force_counts_to_newton(counts, {{lsb_, 0.0, 0.0, lsb_}}, {{0.0, 0.0}});
}

}  // namespace psdtrace
