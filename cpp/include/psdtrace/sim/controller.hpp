#pragma once
//! The controller half of a control tick, for the simulated plant and for real hardware alike:
//! encoder counts -> joint angles -> forward kinematics (the tip estimate), force-sensor counts
//! -> force in robot axes (through the sensor axes at the encoder angles), the PSD chain on the
//! tick's electrode samples (or the demodulated amplitudes a device or the fast PSD model
//! delivers), the force follower, and its Cartesian command -> joint rates through the Jacobian
//! at the encoder angles. Everything it sees and decides is appended to a ControllerRecord.
//!
//! ClosedLoop runs it against the in-process plant; `psdtrace run` runs it over a serial link.

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "psdtrace/calibration.hpp"
#include "psdtrace/follower.hpp"
#include "psdtrace/kinematics.hpp"
#include "psdtrace/online_estimator.hpp"
#include "psdtrace/psd.hpp"
#include "psdtrace/sim/plant.hpp"

namespace psdtrace {

//! Per-tick record of the controller (structure of arrays; pairs are row-major (N, 2)).
struct ControllerRecord {
  std::vector<double> time;                 //!< [s]
  std::vector<std::int64_t> encoder_counts; //!< (N, 2)
  std::vector<std::int32_t> force_counts;   //!< (N, 2) sensor ADC
  std::vector<double> encoder_joints;       //!< (N, 2) joint angles from the encoders [rad]
  std::vector<double> encoder_tip;          //!< (N, 2) forward kinematics of encoder_joints [m]
  std::vector<double> force;                //!< (N, 2) measured force in robot axes (before tare) [N]
  std::vector<std::uint8_t> state;          //!< FollowerState after the tick
  std::vector<double> command_velocity;     //!< (N, 2) follower's (ydot, zdot) [m/s]
  std::vector<double> joint_rate_command;   //!< (N, 2) [rad/s]
  std::vector<double> force_tared;          //!< (N, 2) the follower's tared force [N]
  std::vector<std::uint8_t> in_contact;     //!< the follower's contact flag
  PsdSamples psd;                           //!< the PSD chain's output, one per slot
  // With the online estimator (Controller::use_estimator), per tick:
  std::vector<double> estimate_tool_centre; //!< (N, 2) online estimate of the tool centre [m]
  std::vector<double> estimate_covariance;  //!< (N, 4) its covariance, row-major 2 x 2 [m^2]
  std::vector<double> estimate_led;         //!< (N, 2) online estimate of the LED [m]
  std::vector<double> estimate_gap;         //!< (N, 2) estimated gap positions encoder - joint [rad]
  std::vector<std::uint8_t> estimate_status;//!< OnlineStatus
  std::size_t size() const noexcept { return time.size(); }
};

//! Which tool-centre position the follower's end of travel (and every position test) uses.
enum class PositionReference : std::uint8_t {
  encoder = 0,   //!< forward kinematics of the encoder angles (the paper's)
  estimate = 1,  //!< the online estimator's tool centre (encoders + backlash model + PSD)
};

//! Online estimator options from the robot description: the drives' deadbands (joint side),
//! the encoders' joint-angle quantum, the LED offset.
OnlineEstimatorOptions online_estimator_options(const PlantOptions& plant);

class Controller {
 public:
  //! The arm, encoders, force-sensor scale and PSD chain come from the plant options (what the
  //! controller knows of the machine: for hardware, the same TOML that describes it).
  Controller(const PlantOptions& plant, const FollowerOptions& follower);

  //! One tick. `psd_raw` holds `psd_frames` raw electrode frames (row-major int16, may be 0);
  //! `psd_amplitude` holds `psd_slots` demodulated slots (4 amplitudes each [A], with their
  //! LED index and window time), as a device or the fast PSD model sends. Returns the joint
  //! rates to command [rad/s]; zero when the Jacobian is singular or the follower has stopped.
  Eigen::Vector2d step(double time, const std::array<std::int64_t, 2>& encoder_counts,
                       const std::array<std::int32_t, 2>& force_counts, const std::int16_t* psd_raw,
                       std::size_t psd_frames, const double* psd_amplitude, const std::int32_t* psd_led,
                       const double* psd_time, std::size_t psd_slots);

  //! The same from a plant frame.
  Eigen::Vector2d step(const PlantFrame& frame);

  //! Runs the online estimator every tick on the encoders and each valid PSD sample of the
  //! tool LED through `calibration`, recording it; with reference == estimate the follower's
  //! position (end of travel) is the estimate. Call before the first step(). Throws
  //! InvalidArgument on bad options.
  void use_estimator(const CubicMap& calibration, const OnlineEstimatorOptions& options,
                     PositionReference reference);
  PositionReference position_reference() const noexcept { return reference_; }
  //! The estimator (nullptr unless use_estimator was called).
  const OnlineEstimator* estimator() const noexcept { return estimator_ ? &*estimator_ : nullptr; }
  //! The last tick's estimate (meaningful with an estimator).
  const OnlineEstimate& estimate() const noexcept { return estimate_; }

  const ControllerRecord& record() const noexcept { return record_; }
  const ForceFollower& follower() const noexcept { return follower_; }
  const PanTiltArm& arm() const noexcept { return arm_; }
  const PsdChainOptions& chain_options() const noexcept { return chain_.options(); }
  //! Replaces the PSD chain (its options validated, its state reset): e.g. the dark offsets and
  //! min_intensity a device's preflight measured instead of the camera model's. Before the
  //! first tick; throws InvalidArgument naming a bad field.
  void set_chain_options(const PsdChainOptions& options) { chain_ = PsdChain(options); }
  FollowerState state() const noexcept { return follower_.state(); }
  bool finished() const noexcept { return is_terminal(follower_.state()); }

 private:
  PlantOptions plant_;
  PanTiltArm arm_;
  ForceFollower follower_;
  PsdChain chain_;
  double force_lsb_ = 1.0;
  ControllerRecord record_;
  CubicMap calibration_;
  std::optional<OnlineEstimator> estimator_;
  OnlineEstimate estimate_;
  PositionReference reference_ = PositionReference::encoder;
};

}  // namespace psdtrace
