#pragma once
//! One joint drive of the simulated arm: velocity-controlled motor (speed and acceleration
//! limits) -> gearbox of ratio N -> backlash at the joint side (paper eq. 1) -> joint, with an
//! incremental encoder on the MOTOR shaft. The encoder therefore sees the motion the joint does
//! not make while the gear crosses its gap (the paper's encoder path shift and corner overshoot).
//!
//! Angles: motor_angle [rad, motor shaft]; u = motor_angle / N is the gear's output side before
//! the gap [rad, joint side]; the gap position g = u - joint_angle stays in
//! [deadband_minus, deadband_plus]. Moving up, the joint lags u by deadband_plus; moving down,
//! by deadband_minus. The encoder is zero at motor_angle = 0 (joint angle 0 with the gap at 0):
//! encoder_counts = floor(motor_angle * C / 2 pi), encoder_joint_angle = 2 pi counts / (C N).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "psdtrace/backlash.hpp"

namespace psdtrace {

struct DriveOptions {
  double gear_ratio = 100.0;                 //!< N, motor revolutions per joint revolution [1] (> 0)
  int encoder_counts_per_revolution = 2048;  //!< C, quadrature counts per MOTOR revolution (>= 1)
  double max_motor_speed = 800.0;            //!< |motor speed| limit [rad/s] (> 0)
  double max_motor_acceleration = 2.0e4;     //!< |motor acceleration| limit [rad/s^2] (> 0)
  double deadband_plus = 0.0;                //!< gap edge pushed when moving up, joint side [rad]
  double deadband_minus = 0.0;               //!< gap edge when moving down [rad] (<= deadband_plus)
  double initial_joint_angle = 0.0;          //!< joint angle at start [rad]
  double initial_gap_position = 0.0;         //!< u - joint at start [rad], in [deadband_minus, deadband_plus]
  double initial_motor_speed = 0.0;          //!< motor speed at start [rad/s] (|.| <= max_motor_speed)
  //! First-order response of the velocity loop [s] (>= 0); 0 = reaches the wanted speed as
  //! fast as max_motor_acceleration allows.
  double velocity_time_constant = 0.0;
  //! false: kinematic backlash (eq. 1, the joint moves only when pushed).
  //! true: the joint is an inertia floating in the gap, driven by the external torque passed to
  //! step() (contact, gravity) and viscous friction, caught inelastically by the gap edges.
  bool dynamic_gap = false;
  double joint_inertia = 1.0e-3;             //!< joint-side inertia [kg m^2] (> 0), dynamic_gap only
  double joint_viscous_friction = 1.0e-2;    //!< joint-side damping [N m s/rad] (>= 0), dynamic_gap only
  double joint_coulomb_friction = 0.0;       //!< joint-side dry friction [N m] (>= 0), dynamic_gap only
};

//! Throws InvalidArgument naming the field.
void validate(const DriveOptions& options);

class Drive {
 public:
  explicit Drive(const DriveOptions& options);

  const DriveOptions& options() const noexcept { return options_; }

  //! Advances by dt [s] (> 0; otherwise nothing happens) with the wanted joint rate
  //! [rad/s at the joint = motor rate / N] (non-finite means 0). The motor speed moves toward
  //! N * command (first order with velocity_time_constant, exact discretisation) within the
  //! acceleration limit and stays within the speed limit; the motor angle integrates it
  //! exactly (trapezoid). external_torque [N m, joint side, + pushes the
  //! joint toward larger angles] acts only with dynamic_gap.
  void step(double joint_rate_command, double dt, double external_torque = 0.0) noexcept {
    // The plant's case, inline (its physics substep): kinematic gap, no velocity time constant,
    // the same dt as the last step and a finite command. The same arithmetic as step_general.
    if (plain_ && dt == rate_dt_ && std::isfinite(joint_rate_command)) {
      const double wanted = std::clamp(options_.gear_ratio * joint_rate_command, -options_.max_motor_speed,
                                       options_.max_motor_speed);
      const double max_change = options_.max_motor_acceleration * dt;
      const double speed = motor_speed_ + std::clamp(wanted - motor_speed_, -max_change, max_change);
      motor_angle_ += 0.5 * (motor_speed_ + speed) * dt;
      motor_speed_ = speed;
      const double previous_joint = joint_angle_;
      joint_angle_ = backlash_.step(motor_angle_ * inverse_gear_ratio_);
      joint_rate_ = (joint_angle_ - previous_joint) * inverse_dt_;
      return;
    }
    step_general(joint_rate_command, dt, external_torque);
  }

  //! n steps; external_torques may be null (zero torque). Outputs are written after each
  //! step; any output pointer may be null. Throws InvalidArgument unless dt > 0 and finite.
  void run(const double* joint_rate_commands, const double* external_torques, std::size_t n,
           double dt, double* joint_angles, double* motor_angles, std::int64_t* encoder_counts);

  double motor_angle() const noexcept { return motor_angle_; }   //!< [rad, motor shaft]
  double motor_speed() const noexcept { return motor_speed_; }   //!< [rad/s, motor shaft]
  double joint_angle() const noexcept { return joint_angle_; }   //!< true joint angle [rad]
  double joint_rate() const noexcept { return joint_rate_; }     //!< true joint rate [rad/s]
  //! u - joint_angle [rad], in [deadband_minus, deadband_plus].
  double gap_position() const noexcept { return motor_angle_ / options_.gear_ratio - joint_angle_; }
  std::int64_t encoder_counts() const noexcept;
  //! The joint angle an encoder-based controller believes [rad].
  double encoder_joint_angle() const noexcept;

 private:
  DriveOptions options_;
  Backlash backlash_;  // kinematic gap: input u = motor_angle / N, output the joint angle
  double motor_angle_ = 0.0;
  double motor_speed_ = 0.0;
  double joint_angle_ = 0.0;
  double joint_rate_ = 0.0;
  double inverse_gear_ratio_ = 1.0;             // 1 / N
  double rate_dt_ = NAN, inverse_dt_ = 1.0;  // 1 / dt of the last valid step (kinematic gap; NaN: none)
  bool plain_ = false;  // kinematic gap and velocity_time_constant = 0: step()'s inline case
  void step_general(double joint_rate_command, double dt, double external_torque) noexcept;
};

}  // namespace psdtrace
