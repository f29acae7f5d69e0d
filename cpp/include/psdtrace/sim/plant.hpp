#pragma once
//! The simulated plant: the paper's arm (pan/tilt kinematics, two geared drives with backlash
//! and motor-shaft encoders), the contour and the tool's contact with it, the 2-axis force
//! sensor and the PSD camera watching the LED on the end effector.
//!
//! It is stepped one control tick at a time with joint-rate commands (what a device's motor
//! controllers take) and returns what a device would send back — device time, encoder counts,
//! force-sensor ADC counts and the tick's block of PSD electrode samples — plus the truth
//! (tool centre, joint angles, contact force and point, LED position) that only a simulator
//! knows. Inside a tick the physics runs `physics_rate / control_rate` substeps with the
//! command held; the camera produces `camera.sample_rate / control_rate` raw frames per tick,
//! each substep's frames with the LED where it is during that substep.
//!
//! Fast PSD mode (`fast_psd`): instead of raw frames the camera delivers, for each LED slot
//! that ends in the tick, the demodulated channel amplitudes a lock-in would produce: the
//! noise-free electrode currents of the spot (same optics, radiometry and nonlinearity) plus
//! Gaussian noise of the standard deviation the lock-in's output has (PsdCamera::
//! expected_position_noise, precomputed once as a PsdNoiseModel). The chain's formula and gates
//! then turn them into positions.

#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "psdtrace/control.hpp"
#include "psdtrace/kinematics.hpp"
#include "psdtrace/psd.hpp"
#include "psdtrace/sim/contact.hpp"
#include "psdtrace/sim/contour.hpp"
#include "psdtrace/sim/drive.hpp"
#include "psdtrace/sim/force_sensor.hpp"
#include "psdtrace/sim/psd_camera.hpp"

namespace psdtrace {

struct PlantOptions {
  PanTiltArmOptions arm;              //!< the paper's arm
  DriveOptions linear_x;              //!< joint 0 on the wire: the linear x axis (drive angles in rad of its output shaft)
  double linear_x_lead = 0.01;        //!< linear x axis travel per revolution of its drive's output shaft [m] (> 0)
  DriveOptions pan;                   //!< joint 1 on the wire (pan theta)
  DriveOptions tilt;                  //!< joint 2 on the wire (tilt phi)
  ContactOptions contact;             //!< tool disc and surface
  ForceSensorOptions force_sensor;    //!< 2-axis sensor on the end effector
  PsdCameraOptions camera;            //!< the PSD camera
  double led_offset_y = 0.0;          //!< LED offset from the tool centre in the tool frame, along y [m]
  double led_offset_z = 0.012;        //!< ... along z [m]: the LED sits above the tool disc
  double physics_rate = 1.0e4;        //!< physics substeps per second [Hz] (multiple of control_rate)
  double control_rate = 1.0e3;        //!< control ticks per second [Hz] (> 0)
  bool fast_psd = false;              //!< PSD simulated at the chain's output rate (see file comment)
  std::uint64_t seed = 1;             //!< seeds the force sensor and the camera (their own seeds are derived)

  //! "paper" or "typical" (documented in plant.cpp and the README); throws on another name.
  static PlantOptions preset(const std::string& name);
};

//! Throws InvalidArgument naming a bad field (the parts validate their own options too).
void validate(const PlantOptions& options);

//! The controller options a simulation config implies: what the host of that simulated robot
//! knows (nominal geometry, encoders, deadbands, the force sensor's LSB as its counts->newton
//! matrix, the PSD chain matching the camera), never its truth (noise, bias, seed, light, the
//! contour). `simulate` and the description of a simulation config derive their controller
//! through this one function. run.start_y / max_duration come from `start_y` / `max_duration`.
//! Online estimator options from a simulation config's robot (the estimator models pan and
//! tilt): the drives' deadbands (joint side), the encoders' joint-angle quantum, the LED offset.
OnlineEstimatorOptions online_estimator_options(const PlantOptions& plant);

ControllerOptions nominal_controller_options(const PlantOptions& plant, const FollowerOptions& follower,
                                             double start_y, double max_duration);

//! What a device sends per control tick.
struct PlantFrame {
  double time = 0.0;                             //!< device time at the end of the tick [s]
  std::array<std::int64_t, 3> encoder_counts{};  //!< linear_x, pan, tilt (motor shaft, quadrature counts)
  std::array<std::int32_t, 2> force_counts{};    //!< force sensor ADC, sensor axes
  //! Full mode: raw electrode frames of the tick, (raw_frames_per_tick x 4) row-major int16.
  std::vector<std::int16_t> psd_raw;
  //! Fast mode: demodulated amplitudes [A] of the slots that ended in the tick, (k x 4).
  std::vector<double> psd_amplitude;
  std::vector<std::int32_t> psd_led;             //!< fast mode: LED of each slot
  std::vector<double> psd_time;                  //!< fast mode: window centre of each slot [s]
};

//! What only the simulator knows, at the end of a tick.
struct PlantTruth {
  Eigen::Vector2d tool_centre{0.0, 0.0};   //!< [m]
  Eigen::Vector2d joints{0.0, 0.0};        //!< true joint angles [rad]
  Eigen::Vector2d motor_joint_angles{0.0, 0.0};  //!< motor angle / N [rad] (what encoders measure)
  Eigen::Vector2d contact_force{0.0, 0.0}; //!< force of the surface on the tool, robot axes [N]
  Eigen::Vector2d contact_point{0.0, 0.0}; //!< deepest contact point (tool centre when free) [m]
  Eigen::Vector2d contact_normal{0.0, 1.0};//!< outward normal there
  double penetration = 0.0;                //!< [m]
  bool in_contact = false;
  Eigen::Vector2d led_position{0.0, 0.0};  //!< LED (y, z) [m]
  double tool_angle = 0.0;                 //!< [rad]
  double linear_x = 0.0;                   //!< true position of the linear x axis [m]
  double plane_error = 0.0;                //!< tool centre x - plane_x (how far the tool left the YZ plane) [m]
};

//! Outputs of an open-loop replay (row-major pairs).
struct PlantReplay {
  std::vector<std::int64_t> encoder_counts;  //!< (N, 2)
  std::vector<std::int32_t> force_counts;    //!< (N, 2)
  std::vector<double> tool_centre;           //!< (N, 2) truth [m]
  std::vector<std::int16_t> psd_raw;         //!< (N * raw_frames_per_tick, 4), full PSD mode
  std::vector<double> psd_amplitude;         //!< (M, 4), fast PSD mode
};

class Plant {
 public:
  Plant(const PlantOptions& options, const Contour& contour);

  const PlantOptions& options() const noexcept { return options_; }
  const PanTiltArm& arm() const noexcept { return arm_; }
  const Contour& contour() const noexcept { return contact_.contour(); }
  const PsdCamera& camera() const noexcept { return camera_; }
  const ForceSensor& force_sensor() const noexcept { return force_sensor_; }
  //! Chain options matching the camera (one source of truth for rates, slots and lengths).
  PsdChainOptions chain_options() const { return camera_.chain_options(); }

  int substeps_per_tick() const noexcept { return substeps_; }
  int raw_frames_per_tick() const noexcept { return raw_per_tick_; }
  double control_period() const noexcept { return 1.0 / options_.control_rate; }

  //! Puts the arm at rest at `joints` with each gear's gap at `gap_position` [rad] (clamped to
  //! the deadbands), time and sample counters back to 0, sensors and noise reseeded.
  void reset(const Eigen::Vector2d& joints, const Eigen::Vector2d& gap_position = Eigen::Vector2d::Zero());
  //! The same at the tool centre `tool_centre`; throws InvalidArgument when unreachable.
  void reset_at(const Eigen::Vector2d& tool_centre,
                const Eigen::Vector2d& gap_position = Eigen::Vector2d::Zero());

  //! One control tick with the joint-rate command held, in wire order (linear x axis [m/s],
  //! pan, tilt [rad/s]); fills frame and truth. frame's buffers are resized once (first call)
  //! and reused.
  void step(const Eigen::Vector3d& joint_rate_command, PlantFrame& frame, PlantTruth& truth);
  //! The same with (pan, tilt) only: the linear x axis is commanded 0.
  void step(const Eigen::Vector2d& joint_rate_command, PlantFrame& frame, PlantTruth& truth);

  //! Open loop: one tick per row of joint-rate commands, (N, 3) in wire order or (N, 2)
  //! (pan, tilt), from the current state; throws InvalidArgument on another column count.
  PlantReplay replay(const Eigen::Ref<const RowMatrixXd>& joint_rate_commands);

  double time() const noexcept { return time_; }

  //! LEDs lit from the next tick on: bit k lights LED slot k (the device command's LED enable
  //! mask). All lit after construction and reset. With every bit of the camera's LEDs clear
  //! the camera sees only dark current, ambient light and noise (the dark offsets' frames).
  void set_led_enable_mask(std::uint32_t mask) noexcept { led_enable_mask_ = mask; }
  std::uint32_t led_enable_mask() const noexcept { return led_enable_mask_; }
  //! Encoder-based (pan, tilt) joint angles of a frame's counts [rad] (what a controller computes).
  Eigen::Vector2d encoder_joint_angles(const std::array<std::int64_t, 3>& counts) const noexcept;
  //! Force-sensor counts -> force in robot axes, through the sensor axes at `joints` [N].
  Eigen::Vector2d force_in_robot_axes(const std::array<std::int32_t, 2>& counts,
                                      const Eigen::Vector2d& joints) const noexcept;

 private:
  LedPose led_pose(const Eigen::Vector2d& joints) const noexcept;
  LedPose led_pose(const Eigen::Vector2d& centre, const PanTiltArm::Trig& trig) const noexcept;
  void fast_psd_slot(std::int64_t slot, const LedPose& led, PlantFrame& frame);

  PlantOptions options_;
  PanTiltArm arm_;
  Drive linear_x_, pan_, tilt_;
  ContactModel contact_;
  ForceSensor force_sensor_;
  PsdCamera camera_;
  PsdChainOptions chain_;
  PsdNoiseModel noise_model_;  // the chain's estimator, precomputed (fast PSD mode)
  int substeps_ = 10;
  int raw_per_tick_ = 100;
  int raw_per_substep_ = 10;
  double time_ = 0.0;
  std::int64_t tick_ = 0;
  std::int64_t raw_sample_ = 0;
  std::int64_t next_slot_ = 0;      // fast mode: the next LED slot to end ...
  std::int64_t next_slot_end_ = 0;  // ... and the raw sample index where it ends
  Eigen::Vector2d previous_centre_{0.0, 0.0};
  // libm's cos/sin of the joints at the end of the last tick (the next tick's start; NaN joints:
  // none yet).
  Eigen::Vector2d trig_joints_{NAN, NAN};
  PanTiltArm::Trig joint_trig_;
  ContactResult last_contact_;
  TouchCache touch_cache_;  // the contact query's candidates near the tool (Contour::touching)
  std::array<std::int32_t, 2> last_force_counts_{};
  std::mt19937_64 fast_rng_;
  std::uint32_t led_enable_mask_ = 0xFFFFFFFFu;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace psdtrace
