#pragma once
//! Contour recovery: the encoder path (forward kinematics of the encoder joint angles), the PSD
//! path (LED positions from the calibrated PSD, time-aligned to the control ticks, back to the
//! tool centre through the LED's offset on the end effector), the tool-radius offset along the
//! contact normal taken from the measured force, and arc-length resampling.
//!
//! Per-tick inputs are what a recording holds: tick time [s], encoder joint angles (N, 2)
//! [rad], the follower's (tared) force in robot axes (N, 2) [N] — the force of the surface on
//! the tool, so the outward surface normal at the contact is F/|F| and the contact point is
//! centre - r F/|F| — and a per-tick flag saying the follower was following the contour (not
//! zeroing, approaching, done or stopped). The PSD path also takes the LED positions (M, 2)
//! [m] the calibration map gave for the PSD samples, their times [s] and validity.
//!
//! A polyline is a row-major (N, 2) array of points (y, z) [m] in path order. Its arc length
//! s runs from 0 at the first point to L (the total length) at the last, along the segments.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "psdtrace/kinematics.hpp"
#include "psdtrace/types.hpp"

namespace psdtrace {

//! Cumulative arc length s_i [m] at each point (s_0 = 0). Throws InvalidArgument unless
//! `points` has >= 2 finite rows.
Eigen::VectorXd arc_length(const Eigen::Ref<const RowMatrixX2d>& points);

//! `count` points evenly spaced in arc length, the first and last points kept exactly.
//! Zero-length segments (repeated points) are skipped. Throws InvalidArgument unless
//! `points` has >= 2 finite rows and a positive length, and count >= 2.
RowMatrixX2d resample_by_count(const Eigen::Ref<const RowMatrixX2d>& points, Eigen::Index count);

//! Evenly spaced points at most `spacing` [m] apart: count = ceil(L / spacing) + 1 stations
//! (so the actual spacing L / (count - 1) is <= spacing, both ends kept). A length that is an
//! exact multiple of spacing (within 1e-9 relative) gives the exact spacing.
RowMatrixX2d resample_by_spacing(const Eigen::Ref<const RowMatrixX2d>& points, double spacing);

//! Points of the polyline at the arc lengths `stations` (each clamped to [0, L]; any order).
//! No validation and no allocation: `points` must have >= 2 rows, `cumulative` must be its
//! arc_length(), `out` must have stations.size() rows.
void points_at_arc_length(const Eigen::Ref<const RowMatrixX2d>& points,
                          const Eigen::Ref<const Eigen::VectorXd>& cumulative,
                          const Eigen::Ref<const Eigen::VectorXd>& stations,
                          Eigen::Ref<RowMatrixX2d> out) noexcept;

struct RecoveryOptions {
  double tool_radius = 0.005;             //!< radius of the tool disc [m] (>= 0)
  double contact_force_threshold = 0.3;   //!< |F| above which a tick is in contact [N] (> 0)
  double resample_spacing = 0.0005;       //!< arc-length spacing of the recovered contour, at least [m] (> 0)
  double max_psd_gap = 0.005;             //!< longest time between two valid PSD samples bridged by interpolation [s] (> 0)
  double led_offset_y = 0.0;              //!< LED offset from the tool centre in the tool frame, along y [m] (PlantOptions)
  double led_offset_z = 0.012;            //!< ... along z [m]
  //! Friction removal: the contact normal is the force minus its component along the tool
  //! centre's path, the path's direction taken as the chord between the centres this much arc
  //! length [m] before and after (where the chord is at least this long: not while standing, as
  //! in a double contact at a concave corner, where the force alone points onto the fillet).
  //! 0 = the force direction as measured (the default; a noisy centre path has no usable
  //! direction) [m] (>= 0).
  double tangent_span = 0.0;
  //! ... applied only where the force leans further than this from the path's normal (a
  //! corner the tool rolls over, where friction turns the force by its full angle); below it
  //! the measured direction is kept (on smooth stretches it is the better of the two) [rad] in [0, pi/2]
  double tangent_min_angle = 0.2;
};

//! Throws InvalidArgument naming the bad field.
void validate(const RecoveryOptions& options);

//! Per-tick inputs (see the file comment). Rows of every array = ticks.
struct RecoveryTicks {
  Eigen::VectorXd time;            //!< tick time [s]
  RowMatrixX2d encoder_joints;     //!< joint angles from the encoders [rad]
  RowMatrixX2d force;              //!< measured (tared) force of the surface on the tool, robot axes [N]
  std::vector<std::uint8_t> following;  //!< 1 while the follower follows the contour
};

//! PSD samples already through the calibration map.
struct RecoveryLedTrack {
  Eigen::VectorXd time;            //!< sample time (window centre) [s]
  RowMatrixX2d position;           //!< LED (y, z) from the calibration map [m]
  std::vector<std::uint8_t> valid; //!< 1 = a valid PSD sample
};

//! A recovered path: per-tick tool centres, the contact points in time order and the
//! arc-length resampled contour.
struct RecoveredPath {
  RowMatrixX2d tool_centre;        //!< per tick, in the input's row order [m] (NaN where unknown)
  std::vector<std::uint8_t> used;  //!< per tick: 1 = gave a contact point
  Eigen::VectorXd contact_time;    //!< time of each contact point [s], increasing
  RowMatrixX2d contact_points;     //!< contact points in time order [m]
  RowMatrixX2d contour;            //!< contact_points decimated and resampled (see contact_path) [m]
};

//! Tool centres of the encoder joint angles (forward kinematics), (N, 2) [m].
RowMatrixX2d encoder_tool_centres(const Arm& arm, const Eigen::Ref<const RowMatrixX2d>& encoder_joints);

//! Valid LED samples linearly interpolated at `tick_time`: a tick between two valid samples no
//! more than `max_gap` [s] apart gets their interpolation (a tick exactly on a sample, that
//! sample); any other tick gets NaN and valid 0. Samples may come in any order (sorted by time
//! here; samples at equal times are averaged). Outputs are caller-owned, sized N. Throws
//! InvalidArgument on mismatched sizes or a bad max_gap.
void align_to_ticks(const RecoveryLedTrack& samples, const Eigen::Ref<const Eigen::VectorXd>& tick_time,
                    double max_gap, Eigen::Ref<RowMatrixX2d> position, std::vector<std::uint8_t>& valid);

//! Tool centre of each LED position: led - R(tool_angle(joints)) (led_offset_y, led_offset_z),
//! the tool angle from the encoder joint angles (Plant::led_pose inverted). NaN rows stay NaN.
RowMatrixX2d psd_tool_centres(const Arm& arm, const Eigen::Ref<const RowMatrixX2d>& led_position,
                              const Eigen::Ref<const RowMatrixX2d>& encoder_joints, double led_offset_y,
                              double led_offset_z);

//! Contact points of per-tick tool centres: the ticks that are following, have a finite centre
//! and |force| > contact_force_threshold, in time order (stable for equal times), each moved
//! by tool_radius against the force direction (its component along the path removed when
//! tangent_span > 0). The contour: those points decimated (a point
//! closer than resample_spacing to the last kept one is dropped, the last is kept: no
//! quantisation jitter or standstill), then resampled by arc length every resample_spacing, or
//! coarser when that would give more points than contact points (a noisy path, whose arc length
//! is mostly noise). A path of fewer than 2 distinct points gives an empty contour.
RecoveredPath contact_path(const RecoveryTicks& ticks, const Eigen::Ref<const RowMatrixX2d>& tool_centre,
                           const RecoveryOptions& options);

//! The encoder path: contact_path(encoder_tool_centres(...)).
RecoveredPath recover_encoder_path(const Arm& arm, const RecoveryTicks& ticks, const RecoveryOptions& options);

//! The PSD path: align_to_ticks -> psd_tool_centres -> contact_path.
RecoveredPath recover_psd_path(const Arm& arm, const RecoveryTicks& ticks, const RecoveryLedTrack& led,
                               const RecoveryOptions& options);

}  // namespace psdtrace
