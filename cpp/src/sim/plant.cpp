#include "psdtrace/sim/plant.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/LU>

#include "psdtrace/error.hpp"
#include "common/detail/random.hpp"

namespace psdtrace {
namespace {

constexpr double kTwoPi = 6.283185307179586476925;

using detail::splitmix64;

// cos and sin of q + d from c = cos q, s = sin q (the new angle q_new = q + d): the pair turned by
// d, with sin d and cos d - 1 from their Taylor series for a small step (|d| <= 2^-7: the first
// terms left out are below 3e-22), libm for a larger one; no work when d = 0 (a joint resting in
// its gap). A physics substep moves a joint by well under 1e-3 rad, and the plant starts every
// tick from libm's exact values, so the pair stays within a few ulp of cos/sin(q_new).
inline void turn(double& c, double& s, double q_new, double d) noexcept {
  if (d == 0.0) return;
  if (!(std::abs(d) <= 0.0078125)) {
    c = std::cos(q_new);
    s = std::sin(q_new);
    return;
  }
  constexpr double s3 = -1.0 / 6.0, s5 = 1.0 / 120.0, s7 = -1.0 / 5040.0;
  constexpr double c2 = -0.5, c4 = 1.0 / 24.0, c6 = -1.0 / 720.0;
  const double d2 = d * d;
  const double sin_d = d + d * d2 * (s3 + d2 * (s5 + d2 * s7));
  const double cos_d_minus_1 = d2 * (c2 + d2 * (c4 + d2 * c6));
  const double turned_c = c + (c * cos_d_minus_1 - s * sin_d);
  s = s + (s * cos_d_minus_1 + c * sin_d);
  c = turned_c;
}

// n = a / b when it is a whole number >= 1, else throws naming `field`.
int whole_ratio(const char* field, double a, double b, const char* what) {
  const double ratio = a / b;
  if (!(std::isfinite(ratio) && ratio >= 1.0 - 1e-9 && std::abs(ratio - std::round(ratio)) < 1e-9 * ratio)) {
    check::fail(field, std::string("a whole multiple (>= 1) of ") + what, a);
  }
  return static_cast<int>(std::round(ratio));
}

PlantOptions with_seeds(PlantOptions options) {
  options.force_sensor.seed = splitmix64(options.seed ^ 0x666f726365ull);  // "force"
  options.camera.seed = splitmix64(options.seed ^ 0x63616d657261ull);      // "camera"
  options.camera.start_time = 0.0;
  return options;
}

}  // namespace

PlantOptions PlantOptions::preset(const std::string& name) {
  PlantOptions o;
  // Arm (both presets): the paper's modified SCARA, link 0.35 m from the pan/tilt pivot to
  // the tool centre, pivot at the workspace's mean height: the workspace y in [-0.12, 0.12] m
  // needs |pan| <= 20 deg, z in [-0.05, 0.05] m needs |tilt| <= 8.2 deg.
  o.arm.link_length = 0.35;
  o.arm.pivot_height = 0.0;
  o.arm.plane_x = 0.35;
  o.contact.tool_radius = 0.005;  // a 10 mm tool disc (paper Fig. 1(b): a small round tip)
  o.physics_rate = 1.0e4;
  o.control_rate = 1.0e3;
  if (name == "paper") {
    // Home-made DC gear motors with a planetary gearbox and a magnetic encoder on the motor
    // shaft (paper section II): 66:1 gearbox, 512 quadrature counts per motor revolution.
    // Backlash: the paper reports the encoder contour ~25 mm off in y after a run in -y
    // (section IV, Fig. 5). Moving one way the joint lags the motor by one deadband, so
    // 25 mm at l = 0.35 m is a pan deadband of 0.025 / 0.35 = 0.071 rad (4.1 deg; a gap of
    // 8.2 deg, a worn cheap gear train). The tilt joint carries little reversal in the
    // paper's figures (the shape is right): 0.5 deg each way.
    for (DriveOptions* drive : {&o.pan, &o.tilt}) {
      drive->gear_ratio = 66.0;
      drive->encoder_counts_per_revolution = 512;
      drive->max_motor_speed = 600.0;  // ~5700 rpm no-load of a small DC motor
      drive->max_motor_acceleration = 2.0e4;
    }
    o.pan.deadband_plus = 0.0714;
    o.pan.deadband_minus = -0.0714;
    o.tilt.deadband_plus = 0.0087;
    o.tilt.deadband_minus = -0.0087;
    // The linear x axis (the coupled joints O and O3 of the paper's SCARA, here a lead screw of
    // 10 mm per turn behind a 10:1 gear with the same 512-count motor encoder: 2 um per count);
    // it only keeps the tool in the YZ plane, so its own 0.02 rad gap (32 um) is small.
    o.linear_x.gear_ratio = 10.0;
    o.linear_x.encoder_counts_per_revolution = 512;
    o.linear_x.max_motor_speed = 600.0;
    o.linear_x.max_motor_acceleration = 2.0e4;
    o.linear_x.deadband_plus = 0.02;
    o.linear_x.deadband_minus = -0.02;
    // A strain-gauge 2-axis sensor with a simple bridge amplifier: 50 mN noise, 12-bit ADC
    // over +-20 N (9.8 mN per count), 100 Hz bandwidth.
    o.force_sensor.noise_std = 0.05;
    o.force_sensor.bandwidth = 100.0;
    o.force_sensor.adc_bits = 12;
    o.force_sensor.full_scale = 20.0;
    o.force_sensor.bias = {{0.3, -0.2}};  // removed by the follower's tare
    o.contact.stiffness = 2.0e4;  // a wooden/plastic part through a compliant tip: 1 N per 50 um
    o.contact.damping = 30.0;
    o.contact.friction_coefficient = 0.15;
    o.camera = PsdCameraOptions::preset("paper");
  } else if (name == "typical") {
    // Catalogue parts: a planetary gearhead of 100:1 with 0.4 deg backlash (e.g. maxon GP 32,
    // 0.3-0.5 deg typical no-load backlash: a deadband of 0.2 deg = 0.0035 rad each way) and
    // a 2048-count encoder on the motor.
    for (DriveOptions* drive : {&o.pan, &o.tilt}) {
      drive->gear_ratio = 100.0;
      drive->encoder_counts_per_revolution = 2048;
      drive->max_motor_speed = 800.0;
      drive->max_motor_acceleration = 3.0e4;
      drive->deadband_plus = 0.0035;
      drive->deadband_minus = -0.0035;
    }
    // A ball-screw linear axis: 10 mm lead, 10:1 gear, 2048-count motor encoder (0.5 um per count).
    o.linear_x.gear_ratio = 10.0;
    o.linear_x.encoder_counts_per_revolution = 2048;
    o.linear_x.max_motor_speed = 800.0;
    o.linear_x.max_motor_acceleration = 3.0e4;
    o.linear_x.deadband_plus = 0.0035;
    o.linear_x.deadband_minus = -0.0035;
    // An industrial 2-axis strain-gauge sensor: 10 mN noise, 16-bit over +-20 N, 500 Hz.
    o.force_sensor.noise_std = 0.01;
    o.force_sensor.bandwidth = 500.0;
    o.force_sensor.adc_bits = 16;
    o.force_sensor.full_scale = 20.0;
    o.force_sensor.bias = {{0.1, -0.05}};
    o.contact.stiffness = 5.0e4;
    o.contact.damping = 50.0;
    o.contact.friction_coefficient = 0.15;
    o.camera = PsdCameraOptions::preset("typical");
  } else {
    throw InvalidArgument("preset must be \"paper\" or \"typical\" (got \"" + name + "\")");
  }
  return o;
}

void validate(const PlantOptions& o) {
  check::positive("control_rate", o.control_rate);
  check::positive("physics_rate", o.physics_rate);
  if (o.control_rate > o.physics_rate) {
    check::fail("control_rate", "<= physics_rate (" + std::to_string(o.physics_rate) + " Hz)", o.control_rate);
  }
  whole_ratio("physics_rate", o.physics_rate, o.control_rate, "control_rate");
  check::positive("linear_x_lead", o.linear_x_lead);
  validate(o.linear_x);
  check::finite("led_offset_y", o.led_offset_y);
  check::finite("led_offset_z", o.led_offset_z);
  if (o.camera.led_count != 1) {
    check::fail("camera.led_count", "1 in the plant (one LED on the end effector)", o.camera.led_count);
  }
  whole_ratio("camera.sample_rate", o.camera.sample_rate, o.physics_rate, "physics_rate");
  if (o.fast_psd && !(o.camera.modulation_frequency > 0.0)) {
    check::fail("camera.modulation_frequency", "> 0 with fast_psd (the lock-in's noise model)",
                o.camera.modulation_frequency);
  }
}

Plant::Plant(const PlantOptions& options, const Contour& contour)
    : options_((validate(options), with_seeds(options))),
      arm_(options_.arm),
      linear_x_(options_.linear_x),
      pan_(options_.pan),
      tilt_(options_.tilt),
      contact_(contour, options_.contact),
      force_sensor_(options_.force_sensor),
      camera_(options_.camera),
      chain_(camera_.chain_options()),
      noise_model_(camera_, chain_),
      fast_rng_(splitmix64(options_.seed ^ 0x66617374ull)) {
  substeps_ = whole_ratio("physics_rate", options_.physics_rate, options_.control_rate, "control_rate");
  raw_per_substep_ = whole_ratio("camera.sample_rate", options_.camera.sample_rate, options_.physics_rate,
                                 "physics_rate");
  raw_per_tick_ = raw_per_substep_ * substeps_;
  reset(Eigen::Vector2d(options_.pan.initial_joint_angle, options_.tilt.initial_joint_angle),
        Eigen::Vector2d(options_.pan.initial_gap_position, options_.tilt.initial_gap_position));
}

void Plant::reset(const Eigen::Vector2d& joints, const Eigen::Vector2d& gap_position) {
  DriveOptions pan = options_.pan, tilt = options_.tilt;
  pan.initial_joint_angle = joints[0];
  tilt.initial_joint_angle = joints[1];
  pan.initial_gap_position = std::clamp(gap_position[0], pan.deadband_minus, pan.deadband_plus);
  tilt.initial_gap_position = std::clamp(gap_position[1], tilt.deadband_minus, tilt.deadband_plus);
  pan.initial_motor_speed = tilt.initial_motor_speed = 0.0;
  pan_ = Drive(pan);
  tilt_ = Drive(tilt);
  DriveOptions linear = options_.linear_x;  // at the position that keeps the tool in the plane, gap centred
  linear.initial_joint_angle = arm_.linear_axis(joints) * kTwoPi / options_.linear_x_lead;
  linear.initial_gap_position = std::clamp(0.0, linear.deadband_minus, linear.deadband_plus);
  linear.initial_motor_speed = 0.0;
  linear_x_ = Drive(linear);
  force_sensor_.reset();
  fast_rng_.seed(splitmix64(options_.seed ^ 0x66617374ull));
  normal_.reset();
  led_enable_mask_ = 0xFFFFFFFFu;
  time_ = 0.0;
  tick_ = 0;
  raw_sample_ = 0;
  next_slot_ = 0;
  next_slot_end_ = chain_.samples_per_slot;
  previous_centre_ = arm_.forward(joints);
  trig_joints_ = Eigen::Vector2d(NAN, NAN);
  touch_cache_ = TouchCache();
  contact_.evaluate_cached(previous_centre_, Eigen::Vector2d::Zero(), touch_cache_, last_contact_);
}

void Plant::reset_at(const Eigen::Vector2d& tool_centre, const Eigen::Vector2d& gap_position) {
  Eigen::Vector2d joints;
  if (!arm_.inverse(tool_centre, joints)) {
    throw InvalidArgument("start position (" + std::to_string(tool_centre[0]) + ", " +
                          std::to_string(tool_centre[1]) + ") m is outside the arm's reach");
  }
  reset(joints, gap_position);
}

LedPose Plant::led_pose(const Eigen::Vector2d& joints) const noexcept {
  const PanTiltArm::Trig trig = PanTiltArm::trig(joints);
  return led_pose(arm_.forward_from(trig), trig);
}

LedPose Plant::led_pose(const Eigen::Vector2d& centre, const PanTiltArm::Trig& trig) const noexcept {
  LedPose led;
  led.position = led_position(centre, PanTiltArm::tool_rotation_from(trig),
                              Eigen::Vector2d(options_.led_offset_y, options_.led_offset_z));
  led.axis = PanTiltArm::tool_axis_from(trig);
  return led;
}

Eigen::Vector2d Plant::encoder_joint_angles(const std::array<std::int64_t, 3>& counts) const noexcept {
  return Eigen::Vector2d(
      encoder_counts_to_joint_angle(static_cast<double>(counts[1]), options_.pan.encoder_counts_per_revolution,
                                    options_.pan.gear_ratio),
      encoder_counts_to_joint_angle(static_cast<double>(counts[2]), options_.tilt.encoder_counts_per_revolution,
                                    options_.tilt.gear_ratio));
}

Eigen::Vector2d Plant::force_in_robot_axes(const std::array<std::int32_t, 2>& counts,
                                           const Eigen::Vector2d& joints) const noexcept {
  return sensor_force_to_robot(arm_.sensor_axes(joints), force_sensor_.counts_to_force(counts));
}

void Plant::fast_psd_slot(std::int64_t slot, const LedPose& led, PlantFrame& frame) {
  // What the chain would report for this slot: its expected amplitudes and their noise.
  std::array<double, 4> mean{}, sigma{};
  const std::int64_t led_index = slot % chain_.led_count;  // one division
  const bool lit = (led_enable_mask_ >> static_cast<unsigned>(led_index)) & 1u;
  if (lit) {
    noise_model_.amplitude_statistics(camera_.spot_currents(led).currents, mean, sigma);
  } else {
    noise_model_.amplitude_statistics({{0.0, 0.0, 0.0, 0.0}}, mean, sigma);
  }
  for (std::size_t c = 0; c < 4; ++c) {
    frame.psd_amplitude.push_back(mean[c] + sigma[c] * normal_(fast_rng_));
  }
  frame.psd_led.push_back(static_cast<std::int32_t>(led_index));
  frame.psd_time.push_back(slot_time(chain_, slot));
}

void Plant::step(const Eigen::Vector2d& joint_rate_command, PlantFrame& frame, PlantTruth& truth) {
  step(Eigen::Vector3d(0.0, joint_rate_command[0], joint_rate_command[1]), frame, truth);
}

void Plant::step(const Eigen::Vector3d& joint_rate_command, PlantFrame& frame, PlantTruth& truth) {
  const double dt = 1.0 / options_.physics_rate;
  const double linear_rate = joint_rate_command[0] * kTwoPi / options_.linear_x_lead;  // drive output [rad/s]
  if (!options_.fast_psd && frame.psd_raw.size() != 4 * static_cast<std::size_t>(raw_per_tick_)) {
    frame.psd_raw.assign(4 * static_cast<std::size_t>(raw_per_tick_), 0);
  }
  frame.psd_amplitude.clear();
  frame.psd_led.clear();
  frame.psd_time.clear();

  // Per substep: the joints' sin/cos carried from the last substep by a rotation (turn(), exact
  // libm values at the start of each tick), the kinematics, the sensor axes and the LED from them;
  // the LED pose only where it is used (every substep for raw frames, at the substeps where a
  // slot ends in fast mode); the contact written in place; the force sensor's filter every
  // substep and its ADC sampled at the last one (the only sample a frame carries).
  //
  // In batches of substeps, in three passes: the drives and kinematics of every substep of the
  // batch, then their contact queries, then the force filter and the PSD. The passes are the
  // same calls in the same order for each part as one substep at a time (the drives never read
  // the contact force with the kinematic gap), but the contact queries of a batch no longer wait
  // for each other's force filter and the processor overlaps them, and the camera makes the
  // raw frames of a batch in one call. With the dynamic gap the contact torque of one substep
  // drives the next: batches of one.
  const bool dynamic = options_.pan.dynamic_gap || options_.tilt.dynamic_gap;
  const double rate = options_.physics_rate;
  constexpr int kBatch = 16;
  const int batch = dynamic ? 1 : kBatch;
  std::array<Eigen::Vector2d, kBatch> centres, velocities, forces, axes_u, axes_v;
  std::array<PanTiltArm::Trig, kBatch> trigs;
  std::array<LedPose, kBatch> leds;
  Eigen::Vector2d joints(pan_.joint_angle(), tilt_.joint_angle());
  PanTiltArm::Trig trig = joints == trig_joints_ ? joint_trig_ : PanTiltArm::trig(joints);
  // Pass 1 keeps its running state in scalars (registers): a struct written field by field and
  // read whole a moment later stalls on store forwarding.
  double ct = trig.ct, st = trig.st, cp = trig.cp, sp = trig.sp;
  double pan_angle = joints[0], tilt_angle = joints[1];
  Eigen::Vector2d previous = previous_centre_;
  for (int start = 0; start < substeps_; start += batch) {
    const int count = std::min(batch, substeps_ - start);
    for (int k = 0; k < count; ++k) {
      // Contact torques of the last substep push the joints (dynamic gap option): tau = J^T F.
      const Eigen::Vector2d torque =
          dynamic ? Eigen::Vector2d(arm_.jacobian(Eigen::Vector2d(pan_angle, tilt_angle)).transpose() * last_contact_.force)
                  : Eigen::Vector2d::Zero();
      linear_x_.step(linear_rate, dt);
      pan_.step(joint_rate_command[1], dt, torque[0]);
      tilt_.step(joint_rate_command[2], dt, torque[1]);
      const double pan_moved = pan_.joint_angle(), tilt_moved = tilt_.joint_angle();
      turn(ct, st, pan_moved, pan_moved - pan_angle);
      turn(cp, sp, tilt_moved, tilt_moved - tilt_angle);
      pan_angle = pan_moved;
      tilt_angle = tilt_moved;
      const PanTiltArm::Trig moved{ct, st, cp, sp};
      trigs[k] = moved;
      // The sensor axes' columns (PanTiltArm::sensor_axes_from): (ct, 0) and (-sp st, cp); made
      // here, long before the filter reads them (built just before, each pair of 8-byte stores
      // read as one 16-byte load stalled the filter on store forwarding).
      axes_u[k] = Eigen::Vector2d(ct, 0.0);
      axes_v[k] = Eigen::Vector2d(-sp * st, cp);
      const Eigen::Vector2d centre = arm_.forward_from(moved);
      centres[k] = centre;
      velocities[k] = (centre - previous) * rate;
      previous = centre;
    }
    for (int k = 0; k < count; ++k) {
      contact_.evaluate_cached(centres[k], velocities[k], touch_cache_, last_contact_);
      forces[k] = last_contact_.force;
    }
    const std::int64_t batch_first = raw_sample_;
    for (int k = 0; k < count; ++k) {
      const PanTiltArm::Trig& t = trigs[k];
      force_sensor_.filter_with_axes(forces[k], axes_u[k], axes_v[k], dt);
      raw_sample_ += raw_per_substep_;
      if (options_.fast_psd) {
        if (next_slot_end_ <= raw_sample_) {
          const LedPose led = led_pose(centres[k], t);
          for (; next_slot_end_ <= raw_sample_; next_slot_end_ += chain_.samples_per_slot) {
            fast_psd_slot(next_slot_++, led, frame);
          }
        }
      } else {
        leds[k] = led_pose(centres[k], t);
      }
    }
    if (!options_.fast_psd) {  // the batch's raw frames, the LED at each substep's pose over its samples
      camera_.generate_stretches(leds.data(), (led_enable_mask_ & 1u) ? 1 : 0, static_cast<std::size_t>(count),
                                 static_cast<std::size_t>(raw_per_substep_), batch_first,
                                 frame.psd_raw.data() + 4 * static_cast<std::size_t>(start * raw_per_substep_));
    }
  }
  joints = Eigen::Vector2d(pan_angle, tilt_angle);
  trig = PanTiltArm::Trig{ct, st, cp, sp};
  previous_centre_ = previous;
  force_sensor_.sample(last_force_counts_);
  ++tick_;
  time_ = static_cast<double>(tick_) / options_.control_rate;

  frame.time = time_;
  frame.encoder_counts = {linear_x_.encoder_counts(), pan_.encoder_counts(), tilt_.encoder_counts()};
  frame.force_counts = last_force_counts_;

  truth.joints = joints;
  truth.motor_joint_angles = Eigen::Vector2d(pan_.motor_angle() / options_.pan.gear_ratio,
                                             tilt_.motor_angle() / options_.tilt.gear_ratio);
  truth.tool_centre = previous_centre_;
  truth.contact_force = last_contact_.force;
  truth.in_contact = last_contact_.in_contact;
  truth.contact_point = last_contact_.in_contact ? last_contact_.deepest().point : previous_centre_;
  truth.contact_normal = last_contact_.in_contact ? last_contact_.deepest().normal : Eigen::Vector2d(0.0, 1.0);
  truth.penetration = last_contact_.in_contact ? last_contact_.deepest().penetration : 0.0;
  truth.tool_angle = PanTiltArm::tool_angle_from(trig);
  truth.led_position = led_pose(previous_centre_, trig).position;
  truth.linear_x = linear_x_.joint_angle() * options_.linear_x_lead / kTwoPi;
  // libm's cos/sin of the final joints: the plane error's, and the next tick's start.
  joint_trig_ = PanTiltArm::trig(joints);
  trig_joints_ = joints;
  truth.plane_error = truth.linear_x + options_.arm.link_length * joint_trig_.cp * joint_trig_.ct - options_.arm.plane_x;
}

PlantReplay Plant::replay(const Eigen::Ref<const RowMatrixXd>& joint_rate_commands) {
  const Eigen::Index columns = joint_rate_commands.cols();
  if (columns != 2 && columns != 3) {
    check::fail("joint_rate_commands columns", "3 (linear_x, pan, tilt) or 2 (pan, tilt)", static_cast<double>(columns));
  }
  PlantReplay out;
  const auto ticks = static_cast<std::size_t>(joint_rate_commands.rows());
  out.encoder_counts.reserve(3 * ticks);
  out.force_counts.reserve(2 * ticks);
  out.tool_centre.reserve(2 * ticks);
  if (!options_.fast_psd) out.psd_raw.reserve(4 * ticks * static_cast<std::size_t>(raw_per_tick_));
  PlantFrame frame;
  PlantTruth truth;
  for (std::size_t k = 0; k < ticks; ++k) {
    const auto row = joint_rate_commands.row(static_cast<Eigen::Index>(k));
    if (columns == 3) {
      step(Eigen::Vector3d(row(0), row(1), row(2)), frame, truth);
    } else {
      step(Eigen::Vector2d(row(0), row(1)), frame, truth);
    }
    for (int j = 0; j < 3; ++j) out.encoder_counts.push_back(frame.encoder_counts[j]);
    for (int j = 0; j < 2; ++j) {
      out.force_counts.push_back(frame.force_counts[j]);
      out.tool_centre.push_back(truth.tool_centre[j]);
    }
    out.psd_raw.insert(out.psd_raw.end(), frame.psd_raw.begin(), frame.psd_raw.end());
    out.psd_amplitude.insert(out.psd_amplitude.end(), frame.psd_amplitude.begin(), frame.psd_amplitude.end());
  }
  return out;
}

OnlineEstimatorOptions online_estimator_options(const PlantOptions& plant) {
  OnlineEstimatorOptions o;
  o.led_offset_y = plant.led_offset_y;
  o.led_offset_z = plant.led_offset_z;
  const DriveOptions* drives[2] = {&plant.pan, &plant.tilt};
  for (int j = 0; j < 2; ++j) {
    o.deadband_plus[j] = drives[j]->deadband_plus;
    o.deadband_minus[j] = drives[j]->deadband_minus;
    o.encoder_quantum[j] = 2.0 * 3.141592653589793 /
                           (static_cast<double>(drives[j]->encoder_counts_per_revolution) * drives[j]->gear_ratio);
  }
  return o;
}

ControllerOptions nominal_controller_options(const PlantOptions& plant, const FollowerOptions& follower,
                                             double start_y, double max_duration) {
  validate(plant);
  ControllerOptions o;
  o.arm = ArmType::pan_tilt;
  o.pan_tilt = plant.arm;
  o.led_offset_y = plant.led_offset_y;
  o.led_offset_z = plant.led_offset_z;
  o.tool_radius = plant.contact.tool_radius;
  struct Source {
    const DriveOptions* drive;
    double travel;  // joint travel per drive-output revolution
    double min, max;
  };
  const Source sources[3] = {
      {&plant.linear_x, plant.linear_x_lead, plant.arm.linear_axis_min, plant.arm.linear_axis_max},
      {&plant.pan, kTwoPi, plant.arm.pan_min, plant.arm.pan_max},
      {&plant.tilt, kTwoPi, plant.arm.tilt_min, plant.arm.tilt_max},
  };
  for (std::size_t k = 0; k < 3; ++k) {
    const DriveOptions& d = *sources[k].drive;
    const double unit = sources[k].travel / kTwoPi;  // joint units per drive-output radian
    JointOptions& j = o.joints[k];
    j.gear_ratio = d.gear_ratio;
    j.encoder_counts_per_revolution = d.encoder_counts_per_revolution;
    j.encoder_side = EncoderSide::motor;
    j.sign = 1;
    j.zero_offset = 0.0;
    j.travel_per_revolution = sources[k].travel;
    j.deadband_plus = d.deadband_plus * unit;
    j.deadband_minus = d.deadband_minus * unit;
    j.min = sources[k].min;
    j.max = sources[k].max;
    j.max_rate = d.max_motor_speed / d.gear_ratio * unit;
  }
  // The sensor's LSB as its counts->newton matrix, no offset (the bias is the plant's truth;
  // the follower's tare removes it).
  const ForceSensor sensor(plant.force_sensor);
  o.force_sensor.counts_to_newton = {{sensor.lsb(), 0.0, 0.0, sensor.lsb()}};
  o.force_sensor.offset_counts = {{0.0, 0.0}};
  o.force_sensor.axes = ForceAxes::tool;
  o.force_sensor.adc_bits = plant.force_sensor.adc_bits;
  o.force_sensor.full_scale = plant.force_sensor.full_scale;
  o.psd = PsdCamera(plant.camera).chain_options();
  o.follower = follower;
  o.run.control_rate = plant.control_rate;
  o.run.start_y = start_y;
  o.run.max_duration = max_duration;
  return o;
}

}  // namespace psdtrace
