#pragma once
//! The online, backlash-aware estimate of where the tool really is (fusion area): a causal
//! extended Kalman filter run once per control tick, from the encoders of every joint and each
//! valid PSD sample through the calibration map.
//!
//! Model. Per joint j the gear's gap position g_j = encoder_j - joint_j lies in
//! [deadband_minus_j, deadband_plus_j] (the play operator of paper eq. 1 with slope 1, see
//! backlash.hpp): each tick g_j <- clamp(g_j + delta encoder_j, deadband_minus_j,
//! deadband_plus_j). The state is x = (g_0, d+_0, d-_0, g_1, d+_1, d-_1) with a 6 x 6
//! covariance P: the gap position is a state whose initial value is unknown (prior: the centre
//! of the nominal gap, std half its width), the deadbands start at their nominal values (from
//! the calibration or the robot description) with std deadband_prior_std and may adapt online,
//! within deadband_bound of nominal. The clamp is piecewise linear in x: a joint pushed on an
//! edge takes that edge's value and covariance (exactly like the offline identification's
//! derivative, fusion/detail/backlash_path.hpp); a joint inside its gap keeps g + delta e and
//! gains max(gap_walk, gap_walk_per_width * width)^2 dt of variance (a dynamic gap drifts). The deadbands random-walk at
//! deadband_walk.
//!
//! Measurement. A PSD sample (u, v) through the calibration map is the LED (y, z) =
//! forward(q) + R(tool_angle(q)) led_offset with q = encoder - g, extrapolated from the tick to
//! the sample's window time with the joints' last motion. Its noise std is
//! psd_noise * (mean intensity / intensity)^noise_intensity_exponent, psd_noise learned online
//! from second differences of consecutive valid samples (exponential window of
//! noise_window samples). A sample whose innovation lies beyond outlier_gate (Mahalanobis) is
//! skipped; after reacquire_samples skipped in a row the gap positions' prior variance is put
//! back (the filter re-acquires instead of locking itself out).
//!
//! Without valid samples (a dropout of any length) the estimate runs on the encoders and the
//! model alone, and its covariance grows (gap_walk, deadband_walk). The output is the tool
//! centre forward(q) and the LED, each with its 2 x 2 covariance (J P_gg J^T plus the
//! encoders' quantisation).
//!
//! Every per-tick call is noexcept and allocates nothing (fixed-size Eigen only).

#include <array>
#include <cstdint>

#include <Eigen/Core>

#include "psdtrace/kinematics.hpp"

namespace psdtrace {

namespace detail {
//! The LED and tool centre of the pan/tilt arm with their Jacobians (fusion/detail/pan_tilt_led.hpp).
struct PanTiltPose {
  Eigen::Vector2d tool_centre{0.0, 0.0};
  Eigen::Matrix2d tool_jacobian = Eigen::Matrix2d::Zero();  //!< d tool centre / d joints [m/rad]
  Eigen::Vector2d led{0.0, 0.0};
  Eigen::Matrix2d led_jacobian = Eigen::Matrix2d::Zero();   //!< d led / d joints [m/rad]
};
}  // namespace detail

struct OnlineEstimatorOptions {
  double led_offset_y = 0.0;                 //!< LED offset from the tool centre in the tool frame, y [m]
  double led_offset_z = 0.012;               //!< ... z [m]
  std::array<double, 2> deadband_plus{{0.0, 0.0}};   //!< nominal gap edge moving up, pan / tilt [rad] (>= deadband_minus)
  std::array<double, 2> deadband_minus{{0.0, 0.0}};  //!< nominal gap edge moving down [rad]
  std::array<double, 2> encoder_quantum{{0.0, 0.0}}; //!< joint angle per encoder count [rad] (>= 0)
  double deadband_prior_std = 2.0e-3;        //!< prior std of each deadband about its nominal value [rad] (> 0)
  double deadband_bound = 0.5;               //!< adaptation bound: |d - nominal| <= this * nominal width + deadband_prior_std [1] (>= 0)
  double deadband_walk = 5.0e-5;             //!< random-walk rate of the deadbands [rad/sqrt(s)] (>= 0)
  double gap_walk = 2.0e-4;                  //!< random-walk rate of a gap position inside its gap, at least [rad/sqrt(s)] (>= 0)
  //! ... and at least this times the joint's nominal gap width: a joint floating in a wide gap
  //! (dynamic gap: contact and gravity push it across) moves further [1/sqrt(s)] (>= 0)
  double gap_walk_per_width = 0.014;
  //! A joint inside its gap while its encoder moves by delta e gains (this x delta e)^2 of gap
  //! variance: it may stand (kinematic play) or be dragged along by the contact torque and its
  //! friction (dynamic gap) [1] (>= 0)
  double gap_float_per_motion = 2.0;
  double psd_noise = 5.0e-3;                 //!< single-sample LED noise std per axis until learned (a bound, not a guess) [m] (> 0)
  double noise_window = 2000.0;              //!< valid samples in the noise's exponential window [1] (>= 1)
  double noise_intensity_exponent = 1.0;     //!< noise std ~ (mean intensity / intensity)^this [1] in [0, 2]
  double outlier_gate = 5.0;                 //!< skip a sample whose innovation is beyond this many stds [1] (> 0)
  int reacquire_samples = 200;               //!< skipped samples in a row that reset the gap variance (>= 1)
  int led_slot = 0;                          //!< the PSD's LED slot of the tool LED (>= 0)
  double max_sample_age = 0.05;              //!< a sample older than this before the tick is skipped [s] (> 0)
};

//! Throws InvalidArgument naming the field.
void validate(const OnlineEstimatorOptions& options);

//! What happened to one PSD sample.
enum class OnlineUpdate : std::uint8_t {
  accepted = 0,       //!< used in the update
  invalid = 1,        //!< not a valid sample (status, non-finite values, intensity <= 0)
  outlier = 2,        //!< innovation beyond outlier_gate
  other_led = 3,      //!< another LED slot
  too_old = 4,        //!< older than max_sample_age before the tick
  not_started = 5,    //!< before the first tick
};

//! Where the estimate stands after a tick.
enum class OnlineStatus : std::uint8_t {
  encoders_only = 0,  //!< no PSD sample accepted yet: the encoders and the nominal model
  tracking = 1,       //!< a PSD sample accepted within the last dropout_time
  dropout = 2,        //!< accepted samples before, none recently: encoders + model, covariance growing
};

//! The estimate after a tick (caller-owned, filled in place).
struct OnlineEstimate {
  double time = 0.0;                                   //!< tick time [s]
  Eigen::Vector2d tool_centre{0.0, 0.0};               //!< estimated tool centre (y, z) [m]
  Eigen::Matrix2d tool_centre_covariance = Eigen::Matrix2d::Zero();  //!< [m^2]
  Eigen::Vector2d led{0.0, 0.0};                       //!< estimated LED (y, z) [m]
  Eigen::Matrix2d led_covariance = Eigen::Matrix2d::Zero();          //!< [m^2]
  Eigen::Vector2d joints{0.0, 0.0};                    //!< estimated joint angles encoder - gap [rad]
  Eigen::Vector2d gap{0.0, 0.0};                       //!< gap positions encoder - joint [rad]
  Eigen::Vector2d deadband_plus{0.0, 0.0};             //!< current deadband estimates [rad]
  Eigen::Vector2d deadband_minus{0.0, 0.0};            //!< [rad]
  Eigen::Vector2d psd_noise{0.0, 0.0};                 //!< learned LED noise std at mean intensity (y, z) [m]
  OnlineStatus status = OnlineStatus::encoders_only;
  std::int64_t accepted = 0;                           //!< samples accepted since reset
  std::int64_t rejected = 0;                           //!< samples skipped as outliers since reset
};

class OnlineEstimator {
 public:
  using State = Eigen::Matrix<double, 6, 1>;
  using Covariance = Eigen::Matrix<double, 6, 6>;

  //! Validates the options (throws InvalidArgument naming the field).
  OnlineEstimator(const PanTiltArmOptions& arm, const OnlineEstimatorOptions& options);

  //! Back to the prior; the next tick() starts the filter.
  void reset() noexcept;

  //! One control tick: encoder joint angles [rad] (encoder angle / gear ratio) at `time` [s]
  //! (non-decreasing). Predicts the gap positions through the play operator. A non-finite
  //! input is ignored (returns false, the state is kept).
  bool tick(double time, const Eigen::Vector2d& encoder_joints) noexcept;

  //! One PSD sample of this tick: window time [s], LED (y, z) from the calibration map [m],
  //! its intensity (> 0 for a valid sample), validity and LED slot. Call after tick().
  OnlineUpdate update(double sample_time, const Eigen::Vector2d& led, double intensity, bool valid,
                      int led_slot = 0) noexcept;

  //! The estimate after the last tick() and update()s (computed on demand, no allocation).
  void estimate(OnlineEstimate& out) const noexcept;

  //! Convenience: tick() + estimate().
  void step(double time, const Eigen::Vector2d& encoder_joints, OnlineEstimate& out) noexcept {
    tick(time, encoder_joints);
    estimate(out);
  }

  const OnlineEstimatorOptions& options() const noexcept { return options_; }
  const PanTiltArm& arm() const noexcept { return arm_; }
  const State& state() const noexcept { return x_; }
  const Covariance& covariance() const noexcept { return P_; }
  bool started() const noexcept { return started_; }
  //! Time without an accepted sample after which the status says dropout [s].
  static constexpr double dropout_time = 0.1;

 private:
  void clamp_parameters() noexcept;
  //! The pose at `joints`, from the cache when it holds these joints.
  const detail::PanTiltPose& pose_at(const Eigen::Vector2d& joints) const noexcept;

  PanTiltArm arm_;
  OnlineEstimatorOptions options_;
  Eigen::Vector2d led_offset_{0.0, 0.012};
  State x_ = State::Zero();
  Covariance P_ = Covariance::Zero();
  Eigen::Vector2d encoder_{0.0, 0.0};           // last tick's encoder joints
  Eigen::Vector2d joints_previous_{0.0, 0.0};   // estimated joints at the tick before
  double time_ = 0.0, time_previous_ = 0.0;
  double last_accepted_ = -1.0;
  bool started_ = false;
  std::int64_t accepted_ = 0, rejected_ = 0;
  int rejected_in_row_ = 0;
  // Noise learning: the last two valid samples (intensity-normalised), the mean intensity and
  // the mean squared second difference per axis.
  Eigen::Vector2d noise_variance_{0.0, 0.0};
  double mean_intensity_ = 0.0;
  std::int64_t noise_samples_ = 0;
  Eigen::Vector2d sample_1_{0.0, 0.0}, sample_2_{0.0, 0.0};
  double weight_1_ = 0.0, weight_2_ = 0.0;
  double last_sample_time_ = 0.0;
  int history_ = 0;
  // The last pose computed (estimate() reuses it after an update).
  mutable detail::PanTiltPose pose_;
  mutable Eigen::Vector2d pose_joints_{0.0, 0.0};
  mutable bool pose_valid_ = false;
};

//! Batch over a whole recording (for `psdtrace recover --method online` and tests): runs the
//! estimator tick by tick, the PSD samples fed in time order to the first tick at or after
//! their time. tick_time (N), encoder_joints (N, 2), psd_time (M) non-decreasing, psd_led
//! (M, 2) (NaN where invalid), psd_intensity (M), psd_valid (M) 0/1, psd_led_slot (M) (or
//! empty = all slot 0). Outputs (N, 2) tool centre, (N, 4) tool-centre covariance row-major
//! (cyy, cyz, czy, czz), (N, 2) LED, (N) status. Throws InvalidArgument on bad sizes / order.
struct OnlineTrack {
  RowMatrixX2d tool_centre;
  RowMatrix<double, 4> tool_centre_covariance;
  RowMatrixX2d led;
  RowMatrixX2d gap;
  RowMatrixX2d deadband_plus;
  RowMatrixX2d deadband_minus;
  Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1> status;
  std::int64_t accepted = 0;
  std::int64_t rejected = 0;
};

OnlineTrack run_online_estimator(const PanTiltArmOptions& arm, const OnlineEstimatorOptions& options,
                                 const Eigen::Ref<const Eigen::VectorXd>& tick_time,
                                 const Eigen::Ref<const RowMatrixX2d>& encoder_joints,
                                 const Eigen::Ref<const Eigen::VectorXd>& psd_time,
                                 const Eigen::Ref<const RowMatrixX2d>& psd_led,
                                 const Eigen::Ref<const Eigen::VectorXd>& psd_intensity,
                                 const Eigen::Ref<const Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1>>& psd_valid,
                                 const Eigen::Ref<const Eigen::VectorXi>& psd_led_slot);

}  // namespace psdtrace
