#pragma once
//! Arm-carried calibration of the PSD camera (issue 13): the arm carries its own LED through a
//! grid of points, and the cubic map (u, v) -> (y, z) is fitted jointly with one constant edge
//! offset per joint.
//!
//! Why an offset per joint. A geared joint with backlash lags its motor by the gap: with the
//! encoder on the motor shaft, joint = encoder - g, g somewhere in [edge_minus, edge_plus].
//! Approaching every point with the joint turning up (approach_direction +1) leaves each joint
//! resting on the same edge, g = edge_plus, one unknown constant per joint. The LED's true
//! robot-frame position of point i is then
//!     p_i = tool_point_position(arm, q_i - e, led_offset),   q_i = encoder joint angles,
//! e = the edge offset of each joint (the arm's forward kinematics through the LED offset, from
//! the kinematics area). The fit minimises, over the map coefficients c and e,
//!     1/2 sum_i sum_{o in y, z} C^2 rho(f_io^2 / C^2) + 1/2 sum_j r_j^2,
//!     f_io = sqrt(w_i) (map_o(u_i, v_i) - p_io(e)),
//!     r_j = C (e_j - (gap_centre_j + approach_direction_j * gap_width_j / 2)) / offset_prior_sigma,
//! C = loss_scale, rho the FitOptions loss (as CubicMapFitter, so the y and z residuals of a
//! point are separate residuals).
//!
//! The held-out points are approached from the other direction on every joint: they rest on
//! the other edge e' = e - approach_direction * gap_width. Given the map, e' is fitted to them
//! alone (2 parameters, the same loss); their residuals after that fit are the held-out error
//! (pruning judges by it, as CubicMapFitter does) and gap_width = approach_direction (e - e').
//!
//! The gauge. Shifting every joint's zero moves the whole grid smoothly, and a cubic map follows
//! such a shift almost exactly: the data alone fixes the gap width (the difference of the two
//! edges) well but an edge's absolute position only through the curvature of the kinematics,
//! which is weak. The prior r_j ties the edge to the robot description's convention of where the
//! encoder's zero lies in the gap (gap_centre, 0 = the middle of the gap, as the simulated
//! drives are built) with the gap width the held-out set measures; the fit alternates the joint
//! (map, e) solve and the held-out gap solve until the gap widths settle. A small
//! offset_prior_sigma trusts that convention; a large one lets the curvature decide.
//!
//! The linear x axis of the paper's arm keeps the tool in the YZ plane: its offset does not
//! move the LED in the camera's plane and is not part of this fit. No Ceres type here.

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "psdtrace/calibration.hpp"
#include "psdtrace/kinematics.hpp"
#include "psdtrace/types.hpp"

namespace psdtrace {

struct ArmFitOptions {
  //! Loss, loss_scale, normalize, masks, pruning tolerances and Ceres settings as for
  //! CubicMapFitter (holdout_fraction, seed and points_per_block are not used: the held-out
  //! points are the other-direction set).
  FitOptions fit;
  double led_offset_y = 0.0;    //!< LED offset from the tool centre in the tool frame, along y [m]
  double led_offset_z = 0.012;  //!< ... along z [m]
  //! +1: every fitted point was approached with the joint turning up (it rests on the upper
  //! edge of its gap), -1: turning down. The held-out points were approached the other way.
  std::array<int, 2> approach_direction{{1, 1}};
  //! Encoder angle minus joint angle at the middle of each joint's gap [rad]: where the robot
  //! description puts the encoder's zero (0: the middle of the gap).
  std::array<double, 2> gap_centre{{0.0, 0.0}};
  std::array<double, 2> initial_gap_width{{0.0, 0.0}};  //!< start of the gap widths [rad] (>= 0)
  double offset_prior_sigma = 1.0e-5;  //!< how far an edge may leave the convention [rad] (> 0)
  int max_gap_iterations = 20;         //!< alternations of the joint and the gap solve (>= 1)
  double gap_tolerance = 1.0e-9;       //!< gap widths settled when they move less [rad] (> 0)
  //! Pruning keeps a term whose RMS contribution over the points exceeds this many times the
  //! held-out RMS error: the held-out set fits edge offsets of its own, which absorb part of a
  //! missing term, so its error alone can let a clearly significant term go [1] (> 0; inf: off)
  double prune_significance = 3.0;
};

struct ArmFitReport {
  //! The map's report as CubicMapFitter gives it; its held-out figures are after the held-out
  //! edge fit (so the gap is taken out of them).
  FitReport map;
  std::array<double, 2> edge_offset{};          //!< e: encoder - joint on the fitted points [rad]
  std::array<double, 2> holdout_edge_offset{};  //!< e': on the held-out points [rad] (NaN without them)
  std::array<double, 2> gap_width{};            //!< approach_direction (e - e') [rad] (NaN without held-out points)
  int gap_iterations = 0;                       //!< joint / gap alternations of the final fit
  bool gaps_converged = false;                  //!< the gap widths settled within gap_tolerance
  RowMatrixX2d residuals;          //!< (N, 2) map - reference of the fitted points [m]
  RowMatrixX2d holdout_residuals;  //!< (M, 2) the same for the held-out points, after their edge fit [m]
};

struct ArmFitResult {
  CubicMap map;
  ArmFitReport report;
};

//! The fit described in the file comment. uv (N, 2) averaged PSD positions [m] and joints
//! (N, 2) encoder joint angles [rad] of the fitted points, weights (N) or empty (all 1);
//! holdout_uv / holdout_joints (M, 2) of the other-direction points (M = 0: no gap widths,
//! no pruning). Throws InvalidArgument naming the bad input: non-finite values, size
//! mismatches, negative weights, an approach_direction other than +-1, fewer points than kept
//! terms, pruning without at least 3 held-out points, or degenerate points.
ArmFitResult fit_arm_calibration(const Arm& arm, const ArmFitOptions& options,
                                 const Eigen::Ref<const RowMatrixX2d>& uv,
                                 const Eigen::Ref<const RowMatrixX2d>& joints,
                                 const Eigen::Ref<const Eigen::VectorXd>& weights,
                                 const Eigen::Ref<const RowMatrixX2d>& holdout_uv,
                                 const Eigen::Ref<const RowMatrixX2d>& holdout_joints);

}  // namespace psdtrace
