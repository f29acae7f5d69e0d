#pragma once
//! The host's control tick (area `control`): what a controller knows of a robot — its
//! description, never a simulator model — and the tick that turns one measurement into one
//! command.
//!
//! Per tick, `Controller::step(measurement, command) noexcept`, allocation-free:
//!   1. encoder counts -> joint positions, per joint in wire order:
//!        position = zero_offset + sign * travel_per_revolution * counts / (C * N)   (encoder on the motor)
//!        position = zero_offset + sign * travel_per_revolution * counts / C         (encoder on the joint)
//!      (C = encoder_counts_per_revolution, N = gear_ratio, travel_per_revolution = 2 pi rad
//!      for a rotary joint, the lead in metres for the linear x axis);
//!   2. the arm's joints -> tool centre (forward kinematics): the encoder estimate;
//!   3. force counts c -> newtons: F_s = M (c - c0) (M = counts_to_newton, 2x2 row-major,
//!      c0 = offset_counts); with axes = tool, F_s is in the sensor's two transversal axes and
//!      F = A(q)^-T F_s (A = Arm::sensor_axes at the encoder joints); with axes = robot, F = F_s;
//!   4. the PSD chain on the tick's raw electrode samples (or the device's demodulated slots);
//!   5. the best position estimate: a PositionSource when one is attached (the online
//!      estimator plugs in here), else the encoder estimate;
//!   6. the force follower on (F, estimate); its Cartesian command bounded to |v| <= max_speed;
//!   7. joint rates through the Jacobian at the encoder joints; for pan_tilt the linear x axis
//!      is commanded every tick so the tool stays in the plane x = plane_x (feed-forward of the
//!      pan/tilt motion plus linear_axis_gain times the plane error); every joint bounded to
//!      its max_rate (all scaled together, so the direction is kept);
//!   8. soft limits on the estimate, the joints and the force: reaching one is a safety stop
//!      (zero rates from then on) whose message names the limit and its value.
//!
//! Recording is a separate, optional sink (ControllerRecord::append), called by whoever owns
//! the loop; the tick itself only writes the caller-owned Command.

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "psdtrace/calibration.hpp"
#include "psdtrace/follower.hpp"
#include "psdtrace/kinematics.hpp"
#include "psdtrace/online_estimator.hpp"
#include "psdtrace/psd.hpp"

namespace psdtrace {

//! The most joints any supported arm drives (pan_tilt: linear_x, pan, tilt).
constexpr std::size_t max_joints = 3;

enum class ArmType : std::uint8_t {
  pan_tilt,   //!< the paper's arm: linear x axis, pan, tilt (3 driven joints)
  planar_2r,  //!< a planar two-link arm: shoulder, elbow (2 driven joints)
};

//! Joints of an arm in the order they travel on the wire.
std::size_t joint_count(ArmType arm) noexcept;
//! Name of joint `index` of `arm` ("linear_x", "pan", "tilt" / "shoulder", "elbow"); "" past the end.
const char* joint_name(ArmType arm, std::size_t index) noexcept;

enum class EncoderSide : std::uint8_t {
  motor,  //!< on the motor shaft, before the gearbox: sees the gear's backlash as joint motion
  joint,  //!< on the joint, after the gearbox
};

enum class ForceAxes : std::uint8_t {
  tool,   //!< the sensor's two axes turn with the tool (Arm::sensor_axes); the paper's sensor
  robot,  //!< the sensor measures in robot y and z directly
};

//! One driven joint as the host knows it. Units: rad for rotary joints, m for the linear axis.
struct JointOptions {
  double gear_ratio = 100.0;                  //!< N, motor revolutions per joint revolution [1] (> 0)
  int encoder_counts_per_revolution = 2048;   //!< C, quadrature counts per revolution of the encoder's shaft [counts] (>= 1)
  EncoderSide encoder_side = EncoderSide::motor;  //!< where the encoder sits
  int sign = 1;                               //!< +1 or -1: direction of the counts against the joint's positive direction
  double zero_offset = 0.0;                   //!< joint position at encoder count 0 [rad or m] (finite)
  double travel_per_revolution = 6.283185307179586476925;  //!< joint travel per joint revolution: 2 pi [rad] rotary, the lead [m] linear (> 0)
  double deadband_plus = std::numeric_limits<double>::quiet_NaN();   //!< nominal gap edge when moving up [rad or m]; NaN = unknown (fusion identifies it)
  double deadband_minus = std::numeric_limits<double>::quiet_NaN();  //!< nominal gap edge when moving down [rad or m] (<= deadband_plus); NaN = unknown
  double min = -1.0;                          //!< lowest allowed joint position [rad or m] (finite)
  double max = 1.0;                           //!< highest allowed joint position [rad or m] (> min)
  double max_rate = 1.0;                      //!< largest commanded |joint rate| [rad/s or m/s] (> 0)
};

//! The force sensor's counts -> newton conversion (see the file comment, step 3).
struct ForceCalibration {
  std::array<double, 4> counts_to_newton{{0.01, 0.0, 0.0, 0.01}};  //!< M, row-major 2x2 [N/count]: gains, cross-talk, mounting sign
  std::array<double, 2> offset_counts{{0.0, 0.0}};                 //!< c0, the reading at zero force [counts]
  ForceAxes axes = ForceAxes::tool;                                //!< frame of M (c - c0)
  int adc_bits = 12;                                               //!< ADC resolution [bits] (2..24), checked against the device
  double full_scale = 20.0;                                        //!< sensor range +-full_scale [N] (> 0)
};

//! Soft limits, checked every tick (limits on positions, joints and force stop the run; the
//! speed is bounded). The default box is the paper arm's reach inside its +-1.2 rad joints.
struct SoftLimits {
  double y_min = -0.3;       //!< lowest tool-centre y [m]
  double y_max = 0.3;        //!< highest tool-centre y [m] (> y_min)
  double z_min = -0.3;       //!< lowest tool-centre z [m]
  double z_max = 0.3;        //!< highest tool-centre z [m] (> z_min)
  double max_speed = 0.05;   //!< commanded Cartesian |(ydot, zdot)| is scaled down to this [m/s] (> 0)
  double force_limit = 15.0; //!< |tared force| above this stops the run [N] (> 0)
};

//! Link and run settings the host needs besides the tick ([serial] of a robot description).
struct SerialOptions {
  int baud_rate = 1000000;         //!< UART bridges [bit/s] (>= 1; USB CDC ignores it)
  double hello_timeout = 2.0;      //!< wait for the device's Info after hello [s] (> 0)
  double telemetry_timeout = 0.25; //!< no telemetry for this long = link lost [s] (> 0)
  int watchdog_periods = 2;        //!< the device stops its motors after this many control periods without a command [periods] (>= 1)
};

//! [run] of a robot description.
struct RunOptions {
  double control_rate = 1000.0;   //!< control ticks per second, must equal the device's [Hz] (> 0)
  double start_y = 0.10;          //!< where the tool centre is expected at the first tick, y [m]
  double start_tolerance = 0.05;  //!< the first tick's estimate farther than this from start_y stops the run [m] (> 0; inf = no check)
  double max_duration = 120.0;    //!< the run ends after this much device time [s] (> 0)
};

struct ControllerOptions {
  ArmType arm = ArmType::pan_tilt;    //!< which kinematics
  PanTiltArmOptions pan_tilt;         //!< pan_tilt geometry (link_length, pivot_height, plane_x); its limits come from joints
  Planar2RArmOptions planar_2r;       //!< planar_2r geometry (base, link lengths, elbow branch); its limits come from joints
  double led_offset_y = 0.0;          //!< LED offset from the tool centre in the tool frame, along y [m]
  double led_offset_z = 0.012;        //!< ... along z [m]
  double tool_radius = 0.005;         //!< radius of the tool disc [m] (> 0)
  std::array<JointOptions, max_joints> joints{};  //!< in wire order; the first joint_count(arm) are used
  ForceCalibration force_sensor;      //!< counts -> newtons
  PsdChainOptions psd;                //!< the PSD chain
  FollowerOptions follower;           //!< the force follower (control_period = 1 / run.control_rate)
  SoftLimits limits;                  //!< soft limits
  RunOptions run;                     //!< start check, rate, duration
  double linear_axis_gain = 50.0;     //!< pan_tilt: linear x axis correction of the plane error [1/s] (>= 0)
};

//! Throws InvalidArgument naming the first bad field ("joints.pan.gear_ratio", "limits.y_max", ...).
void validate(const ControllerOptions& options);

//! Wire index of the first of the arm's two kinematic joints (pan_tilt: 1, after the linear x
//! axis; planar_2r: 0).
std::size_t first_arm_joint(ArmType arm) noexcept;

//! A joint's position from its encoder count [rad or m]: zero offset + sign x travel of the
//! counted turns (through the gear for a motor-side encoder).
double joint_position(const JointOptions& joint, std::int64_t counts) noexcept;

//! One encoder count in joint units [rad or m]: travel_per_revolution / counts per revolution of
//! the joint (encoder_counts_per_revolution x gear_ratio for a motor-side encoder).
double encoder_quantum(const JointOptions& joint) noexcept;

//! One count of the force ADC [N]: +-full_scale over adc_bits, full_scale / 2^(adc_bits - 1).
double force_lsb(const ForceCalibration& sensor) noexcept;

//! The wire-order joint rates that turn the arm's two kinematic joints at `arm_rates` [rad/s]:
//! pan_tilt's linear x axis keeps the tool centre in its plane (feed-forward of the arm's rates
//! plus linear_axis_gain on the plane error of `joint_positions`), every joint scaled together to
//! respect its max_rate, each in the device's direction (sign). `arm` must be the options' arm
//! (a PanTiltArm for pan_tilt); `joint_positions` this tick's, wire order. The rates past
//! joint_count(arm) are zero.
void wire_joint_rates(const ControllerOptions& options, const Arm& arm, const Eigen::Vector2d& arm_joints,
                      const Eigen::Vector2d& arm_rates, const std::array<double, max_joints>& joint_positions,
                      std::array<double, max_joints>& rates) noexcept;

//! One tick's measurements (what a device sends). The PSD buffers are borrowed for the call.
struct Measurement {
  double time = 0.0;                                 //!< device time [s]
  std::size_t joint_count = 0;                       //!< encoders present (must equal the arm's)
  std::array<std::int64_t, max_joints> encoder_counts{};  //!< wire order [counts]
  std::array<std::int32_t, 2> force_counts{};        //!< force ADC [counts]
  const std::int16_t* psd_raw = nullptr;             //!< raw frames (psd_frames x 4, row-major) or null
  std::size_t psd_frames = 0;
  const double* psd_amplitude = nullptr;             //!< demodulated slots (psd_slots x 4) [A] or null
  const std::int32_t* psd_led = nullptr;             //!< LED of each slot
  const double* psd_time = nullptr;                  //!< window centre of each slot [s]
  std::size_t psd_slots = 0;
};

//! Why the controller stopped (none while running).
enum class ControlStop : std::uint8_t {
  none,
  end_of_travel,       //!< the follower reached end_y: the run's normal end
  follower,            //!< a safety stop of the follower (force limit, contact lost, no contact found, invalid input)
  position_limit,      //!< the estimate left [y_min, y_max] x [z_min, z_max]
  joint_limit,         //!< a joint left [min, max]
  force_limit,         //!< |tared force| above limits.force_limit
  start_position,      //!< the first tick's estimate was not at run.start_y
  bad_measurement,     //!< wrong joint count or a non-finite value
};

const char* to_string(ControlStop stop) noexcept;

//! One tick's output and what it was computed from (caller-owned, fixed size).
struct Command {
  std::size_t joint_count = 0;
  std::array<double, max_joints> joint_rates{};      //!< to command, wire order [rad/s or m/s]
  std::array<double, max_joints> joint_positions{};  //!< from the encoders, wire order [rad or m]
  Eigen::Vector2d arm_joints{0.0, 0.0};              //!< the arm's two kinematic joints (pan, tilt / shoulder, elbow) [rad]
  Eigen::Vector2d encoder_tool_centre{0.0, 0.0};     //!< forward kinematics of arm_joints [m]
  Eigen::Vector2d estimate{0.0, 0.0};                //!< the best position estimate (limits and follower use it) [m]
  Eigen::Vector2d force{0.0, 0.0};                   //!< measured force in robot axes, before tare [N]
  Eigen::Vector2d velocity{0.0, 0.0};                //!< Cartesian command after the speed bound [m/s]
  FollowerCommand follower;                          //!< the follower's output
  FollowerState state = FollowerState::zeroing;      //!< follower state after the tick
  ControlStop stop = ControlStop::none;              //!< set once the controller has stopped
  std::size_t psd_samples = 0;                       //!< PSD outputs this tick (Controller::tick_psd())
  bool has_online_estimate = false;                  //!< the controller runs the online estimator (use_estimator)
  OnlineEstimate online;                             //!< its estimate after this tick (with has_online_estimate)
};

//! Where the controller's best position estimate comes from. The default is the encoder
//! kinematics; an online estimator implements this and is attached with
//! Controller::set_position_source. Must not allocate or throw.
class PositionSource {
 public:
  virtual ~PositionSource();
  //! The tool-centre estimate [m] for this tick. `command` holds steps 1-4 of the tick
  //! (joint positions, encoder_tool_centre, force; the PSD outputs are in `psd`). Return false to
  //! fall back to the encoder estimate.
  virtual bool estimate(const Measurement& measurement, const Command& command, const PsdSamples& psd,
                        Eigen::Vector2d& tool_centre) noexcept = 0;
};

//! Which tool-centre position the follower's end of travel (and every position test) uses
//! when the controller runs the online estimator.
enum class PositionReference : std::uint8_t {
  encoder = 0,   //!< forward kinematics of the encoder angles (the paper's)
  estimate = 1,  //!< the online estimator's tool centre (encoders + backlash model + PSD)
};

//! Online estimator options from a robot description (pan_tilt): the pan and tilt joints'
//! nominal deadbands (0 where unknown), their encoders' joint-angle quantum, the LED offset.
//! The linear x axis is not modelled by the estimator.
OnlineEstimatorOptions online_estimator_options(const ControllerOptions& options);

//! The online estimator as a PositionSource: each tick the arm's encoder joints, then every
//! PSD sample of the tick through the calibration map. Allocation-free per tick.
class OnlineEstimatorSource final : public PositionSource {
 public:
  OnlineEstimatorSource(const PanTiltArmOptions& arm, const CubicMap& calibration,
                        const OnlineEstimatorOptions& options, PositionReference reference);
  bool estimate(const Measurement& measurement, const Command& command, const PsdSamples& psd,
                Eigen::Vector2d& tool_centre) noexcept override;
  void reset() noexcept { estimator_.reset(); estimate_ = OnlineEstimate{}; }
  const OnlineEstimator& estimator() const noexcept { return estimator_; }
  const OnlineEstimate& last() const noexcept { return estimate_; }
  PositionReference reference() const noexcept { return reference_; }

 private:
  OnlineEstimator estimator_;
  CubicMap calibration_;
  PositionReference reference_;
  OnlineEstimate estimate_;
};

class Controller {
 public:
  //! Validates the options (InvalidArgument naming the field).
  explicit Controller(const ControllerOptions& options);

  //! One control tick. Never throws, never allocates.
  void step(const Measurement& measurement, Command& out) noexcept;

  //! The PSD outputs of the last tick (capacity reserved at construction).
  const PsdSamples& tick_psd() const noexcept { return tick_psd_; }
  //! PSD inputs dropped because a tick brought more than the reserved capacity.
  std::int64_t psd_overflows() const noexcept { return psd_overflows_; }

  //! Attach an estimator (not owned; null = the encoder estimate).
  void set_position_source(PositionSource* source) noexcept { position_source_ = source; }

  //! Runs the online estimator every tick (an owned OnlineEstimatorSource attached as the
  //! position source) on the encoders and each valid PSD sample through `calibration`; its
  //! estimate goes out in Command::online (and so into the record); with reference ==
  //! estimate the controller's position (follower, limits) is the estimate. pan_tilt only;
  //! before the first tick. Throws InvalidArgument on bad options.
  void use_estimator(const CubicMap& calibration, const OnlineEstimatorOptions& options,
                     PositionReference reference);
  PositionReference position_reference() const noexcept {
    return online_ ? online_->reference() : PositionReference::encoder;
  }
  //! The estimator (nullptr unless use_estimator was called).
  const OnlineEstimator* estimator() const noexcept { return online_ ? &online_->estimator() : nullptr; }
  //! The last tick's estimate (meaningful with an estimator).
  const OnlineEstimate& estimate() const noexcept { return online_ ? online_->last() : no_estimate_; }

  const ControllerOptions& options() const noexcept { return options_; }
  const Arm& arm() const noexcept { return *arm_; }
  const ForceFollower& follower() const noexcept { return follower_; }
  const PsdChainOptions& chain_options() const noexcept { return chain_.options(); }
  std::size_t joint_count() const noexcept { return joints_; }
  FollowerState state() const noexcept { return follower_.state(); }
  ControlStop stop() const noexcept { return stop_; }
  //! The run is over: end of travel or a safety stop.
  bool finished() const noexcept { return stop_ != ControlStop::none; }
  //! A safety stop (finished, and not at the end of travel).
  bool safety_stop() const noexcept { return finished() && stop_ != ControlStop::end_of_travel; }
  //! Why it stopped, with the values ("" while running).
  const char* stop_message() const noexcept;

  //! Back to the state before the first tick (follower, chain, stop).
  void reset() noexcept;

  //! Replaces the PSD chain (validated, state reset, its tick buffer re-reserved): e.g. the dark
  //! offsets and min_intensity a device's preflight measured. Before the first tick; throws
  //! InvalidArgument naming a bad field.
  void set_chain_options(const PsdChainOptions& options);
  //! Replace the force sensor's zero reading c0 [counts] (a preflight's tare, off contact) before
  //! the first tick; throws InvalidArgument unless both are finite.
  void set_force_offset(const std::array<double, 2>& offset_counts);

 private:
  void halt(ControlStop why, Command& out) noexcept;

  ControllerOptions options_;
  std::unique_ptr<Arm> arm_;
  std::size_t joints_ = 2;
  ForceFollower follower_;
  PsdChain chain_;
  PsdSamples tick_psd_;
  std::size_t psd_frame_capacity_ = 0;
  std::size_t psd_slot_capacity_ = 0;
  std::int64_t psd_overflows_ = 0;
  PositionSource* position_source_ = nullptr;
  std::optional<OnlineEstimatorSource> online_;
  OnlineEstimate no_estimate_;
  std::int64_t ticks_ = 0;
  ControlStop stop_ = ControlStop::none;
  char stop_message_[200] = {0};
};

//! Per-tick record of a controller (structure of arrays, row-major pairs / (N, J) rows).
//! Appending allocates; it is the optional sink beside the tick.
struct ControllerRecord {
  std::size_t joint_count = 2;              //!< J, columns of encoder_counts, joint_positions, joint_rate_command
  std::vector<double> time;                 //!< [s]
  std::vector<std::int64_t> encoder_counts; //!< (N, J) wire order
  std::vector<std::int32_t> force_counts;   //!< (N, 2) sensor ADC
  std::vector<double> joint_positions;      //!< (N, J) joint positions from the encoders [rad or m]
  std::vector<double> encoder_joints;       //!< (N, 2) the arm's kinematic joints from the encoders [rad]
  std::vector<double> encoder_tool_centre;  //!< (N, 2) forward kinematics of encoder_joints [m]
  std::vector<double> estimate;             //!< (N, 2) the controller's best position estimate [m]
  std::vector<double> force;                //!< (N, 2) measured force in robot axes (before tare) [N]
  std::vector<std::uint8_t> state;          //!< FollowerState after the tick
  std::vector<double> command_velocity;     //!< (N, 2) Cartesian (ydot, zdot) commanded [m/s]
  std::vector<double> joint_rate_command;   //!< (N, J) [rad/s or m/s]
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
  //! Appends one tick (allocates).
  void append(const Measurement& measurement, const Command& command, const PsdSamples& tick_psd);
};

}  // namespace psdtrace
