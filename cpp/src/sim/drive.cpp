#include "psdtrace/sim/drive.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "psdtrace/error.hpp"
#include "psdtrace/kinematics.hpp"

namespace psdtrace {

namespace {

constexpr double kTwoPi = 6.283185307179586476925;

BacklashOptions gap_options(const DriveOptions& options) {
  BacklashOptions gap;
  gap.slope = 1.0;
  gap.deadband_plus = options.deadband_plus;
  gap.deadband_minus = options.deadband_minus;
  gap.initial_output = options.initial_joint_angle;
  return gap;
}

}  // namespace

void validate(const DriveOptions& options) {
  check::positive("gear_ratio", options.gear_ratio);
  check::at_least("encoder_counts_per_revolution", options.encoder_counts_per_revolution, 1);
  check::positive("max_motor_speed", options.max_motor_speed);
  check::positive("max_motor_acceleration", options.max_motor_acceleration);
  check::finite("deadband_plus", options.deadband_plus);
  check::finite("deadband_minus", options.deadband_minus);
  if (!(options.deadband_minus <= options.deadband_plus)) {
    std::ostringstream allowed;
    allowed.precision(12);
    allowed << "<= deadband_plus (" << options.deadband_plus << ")";
    check::fail("deadband_minus", allowed.str(), options.deadband_minus);
  }
  check::finite("initial_joint_angle", options.initial_joint_angle);
  check::in_closed("initial_gap_position", options.initial_gap_position, options.deadband_minus,
                   options.deadband_plus);
  check::in_closed("initial_motor_speed", options.initial_motor_speed, -options.max_motor_speed,
                   options.max_motor_speed);
  check::non_negative("velocity_time_constant", options.velocity_time_constant);
  if (options.dynamic_gap) {
    check::positive("joint_inertia", options.joint_inertia);
    check::non_negative("joint_viscous_friction", options.joint_viscous_friction);
    check::non_negative("joint_coulomb_friction", options.joint_coulomb_friction);
  }
}

Drive::Drive(const DriveOptions& options)
    : options_((validate(options), options)), backlash_(gap_options(options)) {
  inverse_gear_ratio_ = 1.0 / options_.gear_ratio;
  plain_ = !options_.dynamic_gap && !(options_.velocity_time_constant > 0.0);
  joint_angle_ = options_.initial_joint_angle;
  motor_angle_ = options_.gear_ratio * (options_.initial_joint_angle + options_.initial_gap_position);
  motor_speed_ = options_.initial_motor_speed;
  // A joint resting against the edge the motor moves toward starts moving with it.
  const double u_rate = motor_speed_ / options_.gear_ratio;
  const bool pushed = (u_rate > 0.0 && options_.initial_gap_position >= options_.deadband_plus) ||
                      (u_rate < 0.0 && options_.initial_gap_position <= options_.deadband_minus);
  joint_rate_ = pushed ? u_rate : 0.0;
}

void Drive::step_general(double joint_rate_command, double dt, double external_torque) noexcept {
  if (!(dt > 0.0) || !std::isfinite(dt)) return;
  if (!std::isfinite(joint_rate_command)) joint_rate_command = 0.0;
  if (!std::isfinite(external_torque)) external_torque = 0.0;
  const double n = options_.gear_ratio;

  // Velocity loop: slew toward the wanted motor speed within both limits.
  const double wanted = std::clamp(n * joint_rate_command, -options_.max_motor_speed,
                                   options_.max_motor_speed);
  const double max_change = options_.max_motor_acceleration * dt;
  double change = wanted - motor_speed_;
  if (options_.velocity_time_constant > 0.0) {
    change *= -std::expm1(-dt / options_.velocity_time_constant);  // 1 - exp(-dt / tau)
  }
  const double speed = motor_speed_ + std::clamp(change, -max_change, max_change);
  motor_angle_ += 0.5 * (motor_speed_ + speed) * dt;
  motor_speed_ = speed;

  const double u = motor_angle_ * inverse_gear_ratio_;
  const double previous_joint = joint_angle_;
  if (!options_.dynamic_gap) {
    joint_angle_ = backlash_.step(u);
    if (dt != rate_dt_) {  // one division per new dt
      rate_dt_ = dt;
      inverse_dt_ = 1.0 / dt;
    }
    joint_rate_ = (joint_angle_ - previous_joint) * inverse_dt_;
    return;
  }
  // Dynamic gap: free motion (semi-implicit Euler, implicit damping), then the gap edges as
  // inelastic stops that carry the joint along with the gear.
  const double inertia = options_.joint_inertia;
  const double damping = 1.0 + dt * options_.joint_viscous_friction / inertia;
  const double driven = joint_rate_ + dt * external_torque / inertia;
  const double dry = dt * options_.joint_coulomb_friction / inertia;  // rate dry friction can stop
  double free_rate = 0.0;  // sticks when dry friction can hold it
  if (driven > dry) {
    free_rate = (driven - dry) / damping;
  } else if (driven < -dry) {
    free_rate = (driven + dry) / damping;
  }
  const double free_angle = joint_angle_ + free_rate * dt;
  const double lower = u - options_.deadband_plus, upper = u - options_.deadband_minus;
  if (free_angle < lower) {
    joint_angle_ = lower;
    joint_rate_ = motor_speed_ / n;
  } else if (free_angle > upper) {
    joint_angle_ = upper;
    joint_rate_ = motor_speed_ / n;
  } else {
    joint_angle_ = free_angle;
    joint_rate_ = free_rate;
  }
  backlash_.reset(joint_angle_);  // keeps the kinematic state consistent if ever inspected
}

void Drive::run(const double* joint_rate_commands, const double* external_torques, std::size_t n,
                double dt, double* joint_angles, double* motor_angles,
                std::int64_t* encoder_counts_out) {
  check::positive("dt", dt);
  for (std::size_t i = 0; i < n; ++i) {
    step(joint_rate_commands[i], dt, external_torques ? external_torques[i] : 0.0);
    if (joint_angles) joint_angles[i] = joint_angle_;
    if (motor_angles) motor_angles[i] = motor_angle_;
    if (encoder_counts_out) encoder_counts_out[i] = encoder_counts();
  }
}

std::int64_t Drive::encoder_counts() const noexcept {
  return static_cast<std::int64_t>(
      std::floor(motor_angle_ * options_.encoder_counts_per_revolution / kTwoPi));
}

double Drive::encoder_joint_angle() const noexcept {
  return encoder_counts_to_joint_angle(static_cast<double>(encoder_counts()),
                                       options_.encoder_counts_per_revolution, options_.gear_ratio);
}

}  // namespace psdtrace
