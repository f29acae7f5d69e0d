#pragma once
//! The closed loop of the paper's experiments, all in C++: per control tick the plant's frame
//! goes through the same pipeline a real controller runs — encoder counts -> joint angles ->
//! forward kinematics (the tip estimate), force ADC -> force in robot axes (through the sensor
//! axes at the encoder angles), the PSD chain on the tick's electrode samples — then the force
//! follower's Cartesian command becomes joint rates through the Jacobian at the encoder angles.
//! Everything is recorded per tick, with the truth beside it.
//!
//! The loop is advanced in chunks (advance(n)) so a caller can show progress and release the
//! GIL between them.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "psdtrace/follower.hpp"
#include "psdtrace/psd.hpp"
#include "psdtrace/sim/plant.hpp"

namespace psdtrace {

struct ClosedLoopOptions {
  double start_y = 0.10;          //!< start of the tool centre [m]
  double start_clearance = 0.01;  //!< start height above the contour's highest point (+ tool radius) [m] (> 0)
  double max_duration = 120.0;    //!< stop after this much simulated time [s] (> 0)
  bool record_raw_psd = false;    //!< keep every raw electrode frame (full PSD mode only)
  double gap_position_pan = 0.0;  //!< initial gap position of the pan gear [rad] (clamped to its deadbands)
  double gap_position_tilt = 0.0; //!< initial gap position of the tilt gear [rad]
};

void validate(const ClosedLoopOptions& options);

//! Per-tick record (structure of arrays; pairs are row-major (N, 2)).
struct ClosedLoopRecord {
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
  // Truth.
  std::vector<double> true_tip;             //!< (N, 2) [m]
  std::vector<double> true_joints;          //!< (N, 2) [rad]
  std::vector<double> true_force;           //!< (N, 2) [N]
  std::vector<double> true_contact_point;   //!< (N, 2) [m]
  std::vector<double> true_contact_normal;  //!< (N, 2)
  std::vector<std::uint8_t> true_in_contact;
  std::vector<double> true_led;             //!< (N, 2) [m]
  std::vector<double> true_tool_angle;      //!< [rad]
  // The PSD chain's output (one per slot) and, optionally, the raw frames.
  PsdSamples psd;
  std::vector<std::int16_t> psd_raw;        //!< (M, 4)
  std::size_t size() const noexcept { return time.size(); }
};

class ClosedLoop {
 public:
  ClosedLoop(const PlantOptions& plant, const Contour& contour, const FollowerOptions& follower,
             const ClosedLoopOptions& options);

  //! Runs up to `ticks` more control ticks; returns how many ran (fewer once finished).
  std::size_t advance(std::size_t ticks);
  bool finished() const noexcept { return finished_; }
  double time() const noexcept { return plant_.time(); }
  //! Ticks a run of max_duration takes (for progress bars).
  std::size_t max_ticks() const noexcept { return max_ticks_; }

  const ClosedLoopRecord& record() const noexcept { return record_; }
  const Plant& plant() const noexcept { return plant_; }
  const ForceFollower& follower() const noexcept { return follower_; }
  const ClosedLoopOptions& options() const noexcept { return options_; }
  //! Why the run ended: the follower's stop message, "max_duration reached", or "" (running).
  const std::string& end_reason() const noexcept { return end_reason_; }
  Eigen::Vector2d start_position() const noexcept { return start_; }

 private:
  void tick();

  ClosedLoopOptions options_;
  Plant plant_;
  ForceFollower follower_;
  PsdChain chain_;
  ClosedLoopRecord record_;
  PlantFrame frame_;
  PlantTruth truth_;
  Eigen::Vector2d command_{0.0, 0.0};
  Eigen::Vector2d start_{0.0, 0.0};
  std::size_t max_ticks_ = 0;
  bool finished_ = false;
  std::string end_reason_;
};

}  // namespace psdtrace
