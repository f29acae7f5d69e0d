#pragma once
//! The 2-axis force sensor on the end effector (paper section II: strain gauges measuring
//! the two force components transversal to the end effector).
//!
//! Per sample, for the force F the surface exerts on the tool (robot axes, N):
//!   1. into the sensor frame: F_s = A^T F, A = the sensor's two measuring axes as columns
//!      (projected on the YZ plane). For a tool turned by tool_angle a in the plane,
//!      A = R(a) = [[cos a, -sin a], [sin a, cos a]], so F_s = R(-a) F; a = 0 means the tool
//!      points down and the sensor axes are the robot's y and z (the convention of
//!      psdtrace/kinematics.hpp, whose Arm::sensor_axes gives A for the pan/tilt arm).
//!   2. first-order low-pass of bandwidth f_c [Hz], discretised exactly for the step dt with
//!      the input held over the step: y += (1 - exp(-2 pi f_c dt)) (F_s - y); the state
//!      starts at 0 (no load) and bandwidth = 0 disables the filter;
//!   3. + bias (per axis) + white Gaussian noise (per axis, noise_std per sample);
//!   4. ADC: counts = round(value / lsb), lsb = full_scale / 2^(adc_bits-1), clamped to
//!      [-2^(adc_bits-1), 2^(adc_bits-1) - 1].
//! counts_to_force(counts) = counts * lsb gives newtons in the sensor frame back, and
//! sensor_to_robot(F_s, a) = R(a) F_s (or A^-T F_s) returns it to robot axes.

#include <array>
#include <cmath>
#include <cstdint>
#include <random>

#include <Eigen/Core>

#include "psdtrace/types.hpp"

namespace psdtrace {

struct ForceSensorOptions {
  double noise_std = 0.02;                 //!< white noise per axis, per sample [N] (>= 0)
  std::array<double, 2> bias{{0.0, 0.0}};  //!< offset per sensor axis [N] (finite)
  double bandwidth = 200.0;                //!< -3 dB bandwidth of the first-order low-pass [Hz] (>= 0; 0 = none)
  int adc_bits = 12;                       //!< ADC resolution [bits] (2..24)
  double full_scale = 20.0;                //!< ADC range +-full_scale [N] (> 0)
  std::uint64_t seed = 1;                  //!< noise seed
};

class ForceSensor {
 public:
  explicit ForceSensor(const ForceSensorOptions& options);

  const ForceSensorOptions& options() const noexcept { return options_; }

  //! One sample after a step of dt [s] (> 0; a non-positive dt leaves the filter as it
  //! is). Writes the ADC counts of the two sensor axes.
  void measure(const Eigen::Vector2d& force_robot, double tool_angle, double dt,
               std::array<std::int32_t, 2>& counts) noexcept;
  //! Same with explicit sensor axes A = [axis_u axis_v] (columns, projected on the YZ plane;
  //! Arm::sensor_axes gives them): F_s = (axis_u . F, axis_v . F).
  void measure_with_axes(const Eigen::Vector2d& force_robot, const Eigen::Vector2d& axis_u,
                         const Eigen::Vector2d& axis_v, double dt, std::array<std::int32_t, 2>& counts) noexcept;

  //! measure_with_axes in two halves: advance the filter by dt with the force (no sample) ...
  void filter_with_axes(const Eigen::Vector2d& force_robot, const Eigen::Vector2d& axis_u,
                        const Eigen::Vector2d& axis_v, double dt) noexcept {
    if (dt == alpha_dt_) {  // the last step's dt (set only with a filter and dt > 0): inline
      const Eigen::Vector2d force_sensor(axis_u.dot(force_robot), axis_v.dot(force_robot));
      filtered_ += alpha_ * (force_sensor - filtered_);
      return;
    }
    filter_general(force_robot, axis_u, axis_v, dt);
  }
  //! ... and sample the filter's output now (bias, noise, ADC). A caller that reads the ADC
  //! only every k-th step filters every step and samples once: the same statistics, 1/k of the
  //! noise draws.
  void sample(std::array<std::int32_t, 2>& counts) noexcept;

  //! Batch: forces (N, 2), tool angles (N) -> counts (N, 2), one sample per row, dt apart.
  void measure_batch(const Eigen::Ref<const RowMatrixX2d>& forces_robot,
                     const Eigen::Ref<const Eigen::VectorXd>& tool_angles, double dt,
                     Eigen::Ref<RowMatrix<std::int32_t, 2>> counts);

  //! Counts -> newtons in the sensor frame.
  Eigen::Vector2d counts_to_force(const std::array<std::int32_t, 2>& counts) const noexcept;
  double lsb() const noexcept { return lsb_; }

  //! R(-a) F: robot axes -> sensor frame of a tool turned by tool_angle a.
  static Eigen::Vector2d robot_to_sensor(const Eigen::Vector2d& force_robot, double tool_angle) noexcept;
  //! R(a) F_s: sensor frame -> robot axes.
  static Eigen::Vector2d sensor_to_robot(const Eigen::Vector2d& force_sensor, double tool_angle) noexcept;

  //! Filter state to `filtered` (sensor frame, N) and the noise generator to its seed.
  void reset(const Eigen::Vector2d& filtered = Eigen::Vector2d::Zero()) noexcept;

  //! The filter state (sensor frame, before bias and noise) [N].
  const Eigen::Vector2d& filtered() const noexcept { return filtered_; }

 private:
  ForceSensorOptions options_;
  double lsb_ = 1.0;
  std::int64_t code_min_ = 0, code_max_ = 0;
  Eigen::Vector2d filtered_{0.0, 0.0};
  double alpha_dt_ = NAN, alpha_ = 1.0;  // the filter gain of the last valid dt (one expm1 per new dt; NaN: none)
  void filter_general(const Eigen::Vector2d& force_robot, const Eigen::Vector2d& axis_u,
                      const Eigen::Vector2d& axis_v, double dt) noexcept;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace psdtrace
