#pragma once
//! The closed loop of the paper's experiments, all in C++: per control tick the plant's frame
//! goes through the Controller (controller.hpp) — the same pipeline `psdtrace run` drives over
//! a serial link — and its joint rates go back to the plant. The controller's record and the
//! truth are kept per tick.
//!
//! The loop is advanced in chunks (advance(n)) so a caller can show progress and release the
//! GIL between them.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "psdtrace/follower.hpp"
#include "psdtrace/psd.hpp"
#include "psdtrace/control.hpp"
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

//! Per-tick truth beside the controller's record (pairs are row-major (N, 2)).
struct ClosedLoopTruth {
  std::vector<double> tool_centre;     //!< (N, 2) [m]
  std::vector<double> joints;          //!< (N, 2) [rad]
  std::vector<double> force;           //!< (N, 2) [N]
  std::vector<double> contact_point;   //!< (N, 2) [m]
  std::vector<double> contact_normal;  //!< (N, 2)
  std::vector<std::uint8_t> in_contact;
  std::vector<double> led;             //!< (N, 2) [m]
  std::vector<double> tool_angle;      //!< [rad]
  std::vector<double> linear_x;        //!< true linear x axis position [m]
  std::vector<double> plane_error;     //!< tool centre x - plane_x [m]
  std::vector<std::int16_t> psd_raw;   //!< (M, 4) raw electrode frames, with record_raw_psd
};

class ClosedLoop {
 public:
  //! The host's controller from `controller` (a robot description; run.control_rate must equal
  //! the plant's control_rate), against the plant `plant`: they may differ, as a real robot
  //! differs from its description.
  ClosedLoop(const PlantOptions& plant, const Contour& contour, const ControllerOptions& controller,
             const ClosedLoopOptions& options);
  //! The controller the plant's own description implies (nominal_controller_options).
  ClosedLoop(const PlantOptions& plant, const Contour& contour, const FollowerOptions& follower,
             const ClosedLoopOptions& options);

  //! The controller's online estimator (Controller::use_estimator); before the first tick.
  void use_estimator(const CubicMap& calibration, const OnlineEstimatorOptions& options,
                     PositionReference reference) {
    controller_.use_estimator(calibration, options, reference);
  }

  //! Runs up to `ticks` more control ticks; returns how many ran (fewer once finished).
  std::size_t advance(std::size_t ticks);
  bool finished() const noexcept { return finished_; }
  double time() const noexcept { return plant_.time(); }
  //! Ticks a run of max_duration takes (for progress bars).
  std::size_t max_ticks() const noexcept { return max_ticks_; }

  const ControllerRecord& record() const noexcept { return record_; }
  const ClosedLoopTruth& truth() const noexcept { return truth_record_; }
  const Plant& plant() const noexcept { return plant_; }
  const Controller& controller() const noexcept { return controller_; }
  const ForceFollower& follower() const noexcept { return controller_.follower(); }
  const ClosedLoopOptions& options() const noexcept { return options_; }
  //! Why the run ended: the follower's stop message, "max_duration reached", or "" (running).
  const std::string& end_reason() const noexcept { return end_reason_; }
  Eigen::Vector2d start_position() const noexcept { return start_; }

 private:
  void tick();

  ClosedLoopOptions options_;
  Plant plant_;
  Controller controller_;
  ControllerRecord record_;
  ClosedLoopTruth truth_record_;
  PlantFrame frame_;
  PlantTruth truth_;
  Measurement measurement_;
  Command tick_command_;
  Eigen::Vector3d command_{0.0, 0.0, 0.0};
  Eigen::Vector2d start_{0.0, 0.0};
  std::size_t max_ticks_ = 0;
  bool finished_ = false;
  std::string end_reason_;
};

}  // namespace psdtrace
