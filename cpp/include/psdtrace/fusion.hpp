#pragma once
//! Fusion of the encoder path and the PSD path (the paper's future work): one tool-centre path
//! with the encoders' shape at the PSD's absolute position.
//!
//! 1. Identification. The encoder error is the backlash state of each joint (paper eq. 1): the
//!    joint angle is q_j = Backlash(encoder angle; deadband_plus, deadband_minus, initial gap)
//!    (the Backlash play operator with slope 1, initial_output = encoder[0] - initial gap).
//!    With a frame offset (dy, dz) between the PSD's frame and the robot's, the LED is
//!      led(t) = forward(q(t)) + R(tool_angle(q(t))) * led_offset + (dy, dz).
//!    A robust (Huber) Ceres fit of this model to the PSD's LED positions gives, per joint, the
//!    deadbands and initial gap, and the offset. PSD samples are weighted by their weight
//!    (intensity, 0 = invalid; weight = inverse variance up to a common factor) and averaged in
//!    bins of bin_duration; the model is interpolated linearly between ticks to the bins' times.
//!    The play operator's output is piecewise linear in the parameters: its derivatives are
//!    propagated sample by sample (exact almost everywhere) and the deadbands are parametrised
//!    as a centre and a width >= 0. The deadbands' centre and the frame offset are nearly
//!    interchangeable (both move the whole path), so the offset has a Gaussian prior of
//!    frame_offset_prior. The single-sample PSD noise (per axis) is estimated from the data
//!    (median absolute second differences of the PSD path) and scales the residuals, so the
//!    Huber threshold is in units of that noise. The cost is piecewise in the deadbands (an edge
//!    a joint rarely pushes on has a gradient only there), so 3 x 3 starting gap widths are
//!    solved on decimated ticks and bins and the best start is refined on all of them.
//! 2. Blending. What remains, r = psd_led - model led at each PSD sample, is smoothed per axis
//!    by a Rauch-Tung-Striebel smoother of a random walk observed in white noise; the walk's rate
//!    and the white noise are estimated from the residual itself (robust variances of its
//!    increments at two lags). The fused tool centre at tick k is the corrected encoder tool
//!    centre + offset + the smoothed residual there: the path is in the PSD's frame (the
//!    absolute reference), the corrected encoder path shifted by the identified offset.
//! 3. If the data cannot support the fit (too few valid PSD samples, or too small a valid
//!    fraction) the result says so in `reason` and falls back to the better single source
//!    (`source` names it); a joint without reversals keeps the edge it never pushed on
//!    unidentified (`*_observed` false, its value not meaningful).

#include <array>
#include <limits>
#include <string>

#include <Eigen/Core>

#include "psdtrace/kinematics.hpp"
#include "psdtrace/types.hpp"

namespace psdtrace {

struct FusionOptions {
  double led_offset_y = 0.0;          //!< LED offset from the tool centre in the tool frame, y [m]
  double led_offset_z = 0.012;        //!< ... z [m]
  double bin_duration = 0.01;         //!< PSD samples averaged per identification residual [s] (> 0)
  double huber_threshold = 2.0;       //!< Huber loss threshold in units of the estimated noise [1] (> 0)
  double frame_offset_prior = 1.0e-3; //!< std of the Gaussian prior on (dy, dz) [m] (> 0)
  //! identify (dy, dz); false keeps them 0. Off by default: with the paper's arm (small angles)
  //! the offset and the deadbands' centres move the path almost alike, so fitting both trades
  //! one against the other (measured: pan deadband_minus 3 % off instead of 0.3 %, with the
  //! PSD's off-centre error taken for an offset); the blend absorbs a real small offset anyway.
  bool fit_frame_offset = false;
  bool smooth_residual = true;        //!< blend the remaining residual with the RTS smoother
  int max_iterations = 100;           //!< Ceres iterations per solve (>= 1)
  int start_decimation = 10;          //!< ticks kept per start of the multi-start search [1] (>= 1)
  double min_valid_fraction = 0.2;    //!< fewer valid PSD samples than this fraction: fall back [1] in [0, 1]
  int min_valid_samples = 200;        //!< fewer valid PSD samples than this: fall back (>= 1)
  double reversal_threshold = 1.0e-3; //!< encoder travel that counts a direction change [rad] (> 0)
  double smoother_lag = 2.0;          //!< long lag for the residual's random-walk rate [s] (> 0)
  double outlier_gate = 5.0;          //!< smoother skips samples this many stds off [1] (> 0)
  //! Variance-adaptive residual walk: where the residual changes faster than the global walk
  //! rate q lets the smoother follow (a joint thrown across a dynamic gap), the rate is raised
  //! locally to q x clamp(3 (E - 1 - walk_adapt_margin), 1, walk_adapt_max), E the squared
  //! difference of the residual's means over the smoother's time constant after and before the
  //! sample in units of its noise variance (1 where the walk holds), averaged over +-that time.
  double walk_adapt_margin = 5.0;     //!< E's excess over 1 that raises no rate [1] (>= 0)
  double walk_adapt_max = 100.0;      //!< bound of the local rate factor; 1 turns the adaptation off [1] (>= 1)
  //! Deadband priors per joint [rad], e.g. the arm-carried calibration's identified edges
  //! (cal.json version 2): when both are finite (plus >= minus) that gap is one more start of
  //! the multi-start search, alongside the fixed grid. NaN: none.
  std::array<double, 2> prior_deadband_plus{{std::numeric_limits<double>::quiet_NaN(),
                                             std::numeric_limits<double>::quiet_NaN()}};
  std::array<double, 2> prior_deadband_minus{{std::numeric_limits<double>::quiet_NaN(),
                                              std::numeric_limits<double>::quiet_NaN()}};
};

//! Throws InvalidArgument naming the field.
void validate(const FusionOptions& options);

enum class FusionSource { fused = 0, encoder = 1, psd = 2 };

//! What the identification found for one joint [rad].
struct JointBacklashEstimate {
  double deadband_plus = 0.0;    //!< gap edge pushed when the joint moves up [rad]
  double deadband_minus = 0.0;   //!< gap edge pushed moving down [rad]
  double initial_gap = 0.0;      //!< encoder - joint before the first tick [rad]
  int reversals = 0;             //!< direction changes of the encoder (beyond reversal_threshold)
  bool plus_observed = false;    //!< the joint pushed on deadband_plus during the run
  bool minus_observed = false;   //!< ... on deadband_minus
};

struct FusionResult {
  FusionSource source = FusionSource::fused;
  std::string reason;                     //!< why a fallback was taken ("" when fused)
  RowMatrixX2d tool_centre;               //!< (N, 2) the fused (or fallback) path at the ticks [m]
  RowMatrixX2d corrected_tool_centre;     //!< (N, 2) backlash-corrected encoder path + offset [m]
  RowMatrixX2d joints;                    //!< (N, 2) backlash-corrected joint angles [rad]
  std::array<JointBacklashEstimate, 2> backlash{};
  Eigen::Vector2d frame_offset{0.0, 0.0}; //!< (dy, dz) PSD frame - robot frame [m]
  Eigen::Vector2d psd_noise{0.0, 0.0};    //!< estimated single-sample PSD noise std (y, z) [m]
  Eigen::Vector2d residual_walk{0.0, 0.0};//!< estimated random-walk rate of the residual (y, z) [m/sqrt(s)]
  double encoder_noise = 0.0;             //!< tool-centre std of encoder quantisation [m] (from the quantum)
  double valid_fraction = 0.0;            //!< PSD samples with weight > 0 [1]
  double residual_rms_encoder = 0.0;      //!< weighted RMS of PSD - uncorrected encoder LED [m]
  double residual_rms_corrected = 0.0;    //!< ... after the identification [m]
  int iterations = 0;                     //!< Ceres iterations
  bool converged = false;                 //!< Ceres reports convergence
};

//! The blend's smoother: a scalar Rauch-Tung-Striebel smoother of a random walk of `rate`
//! [unit^2/s] observed at increasing `time` [s] as `values` with `variance` (> 0) each; an
//! observation whose innovation exceeds `gate` stds is skipped. Writes the smoothed values into
//! `out` (caller-owned, same size). Throws InvalidArgument on sizes, order or non-finite input.
void smooth_random_walk(const Eigen::Ref<const Eigen::VectorXd>& time, const Eigen::Ref<const Eigen::VectorXd>& values,
                        const Eigen::Ref<const Eigen::VectorXd>& variance, double rate, double gate,
                        Eigen::Ref<Eigen::VectorXd> out);

//! The identification's cost (fusion/detail/backlash_path.hpp) evaluated directly, for checks of
//! its hand-written Jacobian: bins given as (tick index, fraction to the next tick, LED (K, 2),
//! scale); parameters (8) = pan (centre, width, gap_fraction), tilt (same), frame offset (dy,
//! dz). Returns the 2K residuals and, with `jacobian` non-null, their (2K, 8) Jacobian.
//! Throws InvalidArgument on sizes or out-of-range bin ticks.
Eigen::VectorXd backlash_path_cost(const Arm& arm, const Eigen::Vector2d& led_offset,
                                   const Eigen::Ref<const RowMatrixX2d>& encoder_joints,
                                   const Eigen::Ref<const Eigen::VectorXi>& bin_tick,
                                   const Eigen::Ref<const Eigen::VectorXd>& bin_fraction,
                                   const Eigen::Ref<const RowMatrixX2d>& bin_led,
                                   const Eigen::Ref<const Eigen::VectorXd>& bin_scale, const Eigen::Vector2d& noise,
                                   double huber_threshold, const Eigen::Matrix<double, 8, 1>& parameters,
                                   Eigen::MatrixXd* jacobian);

class Fusion {
 public:
  //! Keeps a reference to `arm`: it must outlive the Fusion.
  Fusion(const Arm& arm, const FusionOptions& options);

  const FusionOptions& options() const noexcept { return options_; }

  //! tick_time (N) [s] increasing; encoder_joints (N, 2) [rad] (encoder angle / gear ratio);
  //! encoder_quantum (2) joint angle per count [rad] (>= 0); psd_time (M) [s] increasing;
  //! psd_led (M, 2) LED positions from the calibration map [m]; psd_weight (M) >= 0, 0 for an
  //! invalid sample. Throws InvalidArgument on sizes / non-finite / unordered inputs.
  FusionResult run(const Eigen::Ref<const Eigen::VectorXd>& tick_time,
                   const Eigen::Ref<const RowMatrixX2d>& encoder_joints,
                   const Eigen::Vector2d& encoder_quantum,
                   const Eigen::Ref<const Eigen::VectorXd>& psd_time,
                   const Eigen::Ref<const RowMatrixX2d>& psd_led,
                   const Eigen::Ref<const Eigen::VectorXd>& psd_weight) const;

  //! The model LED path (N, 2) [m] for given backlash parameters and offset (what the fit
  //! compares with the PSD), and the joint angles it implies (N, 2) [rad].
  void model_led(const Eigen::Ref<const RowMatrixX2d>& encoder_joints,
                 const std::array<JointBacklashEstimate, 2>& backlash, const Eigen::Vector2d& frame_offset,
                 Eigen::Ref<RowMatrixX2d> joints, Eigen::Ref<RowMatrixX2d> led) const;

 private:
  const Arm& arm_;
  FusionOptions options_;
};

}  // namespace psdtrace
