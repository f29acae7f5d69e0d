#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/LU>

#include "psdtrace/control.hpp"
#include "psdtrace/error.hpp"

namespace psdtrace {
namespace {

std::unique_ptr<Arm> make_arm(const ControllerOptions& o) {
  if (o.arm == ArmType::pan_tilt) return std::make_unique<PanTiltArm>(o.pan_tilt);
  return std::make_unique<Planar2RArm>(o.planar_2r);
}

}  // namespace

std::size_t first_arm_joint(ArmType arm) noexcept { return arm == ArmType::pan_tilt ? 1 : 0; }

double joint_position(const JointOptions& j, std::int64_t counts) noexcept {
  const double turns = encoder_counts_to_joint_position(static_cast<double>(counts), j.encoder_counts_per_revolution,
                                                       j.encoder_side == EncoderSide::motor ? j.gear_ratio : 1.0,
                                                       j.travel_per_revolution);
  return j.zero_offset + static_cast<double>(j.sign) * turns;
}

double encoder_quantum(const JointOptions& joint) noexcept {
  const double counts = joint.encoder_side == EncoderSide::motor
                            ? static_cast<double>(joint.encoder_counts_per_revolution) * joint.gear_ratio
                            : static_cast<double>(joint.encoder_counts_per_revolution);
  return joint.travel_per_revolution / counts;
}

double force_lsb(const ForceCalibration& sensor) noexcept {
  return sensor.full_scale / std::ldexp(1.0, sensor.adc_bits - 1);
}

OnlineEstimatorOptions online_estimator_options(const ControllerOptions& options) {
  OnlineEstimatorOptions o;
  o.led_offset_y = options.led_offset_y;
  o.led_offset_z = options.led_offset_z;
  const std::size_t first = first_arm_joint(options.arm);
  for (int j = 0; j < 2; ++j) {
    const JointOptions& joint = options.joints[first + static_cast<std::size_t>(j)];
    o.deadband_plus[j] = std::isfinite(joint.deadband_plus) ? joint.deadband_plus : 0.0;
    o.deadband_minus[j] = std::isfinite(joint.deadband_minus) ? joint.deadband_minus : 0.0;
    o.encoder_quantum[j] = encoder_quantum(joint);
  }
  return o;
}

OnlineEstimatorSource::OnlineEstimatorSource(const PanTiltArmOptions& arm, const CubicMap& calibration,
                                             const OnlineEstimatorOptions& options, PositionReference reference)
    : estimator_(arm, options), calibration_(calibration), reference_(reference) {}

bool OnlineEstimatorSource::estimate(const Measurement& m, const Command& command, const PsdSamples& psd,
                                     Eigen::Vector2d& tool_centre) noexcept {
  estimator_.tick(m.time, command.arm_joints);
  for (std::size_t i = 0; i < psd.size(); ++i) {
    Eigen::Vector2d led(NAN, NAN);
    const bool valid = psd.valid[i] != 0;
    if (valid) calibration_.evaluate(psd.u[i], psd.v[i], led[0], led[1]);
    estimator_.update(psd.time[i], led, psd.intensity[i], valid, psd.led[i]);
  }
  estimator_.estimate(estimate_);
  tool_centre = estimate_.tool_centre;
  return reference_ == PositionReference::estimate;
}


void Controller::use_estimator(const CubicMap& calibration, const OnlineEstimatorOptions& options,
                               PositionReference reference) {
  if (ticks_ > 0) throw InvalidArgument("use_estimator must be called before the first tick");
  if (options_.arm != ArmType::pan_tilt) throw InvalidArgument("use_estimator: the online estimator models a pan_tilt arm");
  online_.emplace(options_.pan_tilt, calibration, options, reference);
  position_source_ = &*online_;
}

Controller::Controller(const ControllerOptions& options)
    : options_((validate(options), options)),
      arm_(make_arm(options_)),
      joints_(psdtrace::joint_count(options_.arm)),
      follower_(options_.follower),
      chain_(options_.psd) {
  // Room for four times the nominal raw frames of a tick, and 64 demodulated slots.
  const double nominal = options_.psd.sample_rate / options_.run.control_rate;
  psd_frame_capacity_ = static_cast<std::size_t>(std::ceil(4.0 * nominal)) + 16;
  psd_slot_capacity_ = 64;
  tick_psd_.reserve(chain_.max_outputs(psd_frame_capacity_) + psd_slot_capacity_);
}

const char* Controller::stop_message() const noexcept {
  if (stop_ == ControlStop::end_of_travel || stop_ == ControlStop::follower) return follower_.stop_message();
  return stop_message_;
}

void Controller::reset() noexcept {
  follower_.reset();
  chain_.reset();
  if (online_) online_->reset();
  tick_psd_.clear();
  ticks_ = 0;
  stop_ = ControlStop::none;
  stop_message_[0] = '\0';
}

void Controller::set_chain_options(const PsdChainOptions& options) {
  chain_ = PsdChain(options);
  options_.psd = options;
  const double nominal = options.sample_rate / options_.run.control_rate;
  psd_frame_capacity_ = static_cast<std::size_t>(std::ceil(4.0 * nominal)) + 16;
  tick_psd_.reserve(chain_.max_outputs(psd_frame_capacity_) + psd_slot_capacity_);
}

void Controller::set_force_offset(const std::array<double, 2>& offset_counts) {
  check::finite("force_sensor.offset_counts[0]", offset_counts[0]);
  check::finite("force_sensor.offset_counts[1]", offset_counts[1]);
  options_.force_sensor.offset_counts = offset_counts;
}

void Controller::halt(ControlStop why, Command& out) noexcept {
  if (stop_ == ControlStop::none) stop_ = why;
  out.stop = stop_;
}

namespace {
// wire_joint_rates with the pan/tilt arm's cos/sin of the arm joints given (trig; null for other arms).
void wire_rates(const ControllerOptions& o, const Arm& arm, const PanTiltArm::Trig* trig,
                const Eigen::Vector2d& arm_rates, const std::array<double, max_joints>& joint_positions,
                std::array<double, max_joints>& out) noexcept {
  const std::size_t joints = joint_count(o.arm);
  std::array<double, max_joints> rates{};
  if (o.arm == ArmType::pan_tilt) {
    const double l = o.pan_tilt.link_length;
    const PanTiltArm::Trig& t = *trig;
    const double feed_forward = l * t.cp * t.st * arm_rates[0] + l * t.sp * t.ct * arm_rates[1];
    const double wanted = static_cast<const PanTiltArm&>(arm).linear_axis_from(t);
    rates[0] = feed_forward + o.linear_axis_gain * (wanted - joint_positions[0]);
    rates[1] = arm_rates[0];
    rates[2] = arm_rates[1];
  } else {
    rates[0] = arm_rates[0];
    rates[1] = arm_rates[1];
  }
  double scale = 1.0;
  for (std::size_t k = 0; k < joints; ++k) {
    const double magnitude = std::abs(rates[k]);
    if (magnitude > o.joints[k].max_rate) scale = std::min(scale, o.joints[k].max_rate / magnitude);
  }
  out.fill(0.0);
  for (std::size_t k = 0; k < joints; ++k) {
    const double rate = scale < 1.0 ? rates[k] * scale : rates[k];
    out[k] = o.joints[k].sign == 1 ? rate : -rate;  // in the device's direction
  }
}
}  // namespace

void Controller::step(const Measurement& m, Command& out) noexcept {
  const ControllerOptions& o = options_;
  out.joint_count = joints_;
  out.joint_rates.fill(0.0);
  out.joint_positions.fill(0.0);
  ++ticks_;

  const bool well_formed = m.joint_count == joints_ && std::isfinite(m.time);
  if (!well_formed && stop_ == ControlStop::none) {
    std::snprintf(stop_message_, sizeof(stop_message_),
                  "bad measurement: %zu encoder channels (the robot description has %zu joints), time %g s",
                  m.joint_count, joints_, m.time);
    halt(ControlStop::bad_measurement, out);
  }

  // 1-2. Encoders -> joint positions -> the arm's joints -> tool centre.
  for (std::size_t k = 0; k < joints_ && k < m.joint_count; ++k) {
    out.joint_positions[k] = joint_position(o.joints[k], m.encoder_counts[k]);
  }
  const std::size_t first = first_arm_joint(o.arm);
  out.arm_joints = Eigen::Vector2d(out.joint_positions[first], out.joint_positions[first + 1]);
  // The pan/tilt arm's kinematics below (tool centre, Jacobian, linear axis) from one evaluation
  // of the joints' cos/sin; the same values as the Arm calls.
  const PanTiltArm* pan_tilt = o.arm == ArmType::pan_tilt ? static_cast<const PanTiltArm*>(arm_.get()) : nullptr;
  const PanTiltArm::Trig trig = pan_tilt != nullptr ? PanTiltArm::trig(out.arm_joints) : PanTiltArm::Trig();
  out.encoder_tool_centre = pan_tilt != nullptr ? pan_tilt->forward_from(trig) : arm_->forward(out.arm_joints);

  // 3. Force counts -> newtons (sensor frame) -> robot axes.
  const ForceCalibration& f = o.force_sensor;
  const Eigen::Vector2d sensed = force_counts_to_newton(m.force_counts, f.counts_to_newton, f.offset_counts);
  // (arm_->sensor_axes, not sensor_axes_from(trig) inlined here: that lets the compiler fold the
  // matrix's zero into the inverse and round the force differently.)
  out.force = f.axes == ForceAxes::tool ? sensor_force_to_robot(arm_->sensor_axes(out.arm_joints), sensed) : sensed;

  // 4. The PSD chain on this tick's samples, or the demodulated slots (within the reserved room).
  tick_psd_.clear();
  if (m.psd_raw != nullptr && m.psd_frames > 0) {
    const std::size_t frames = std::min(m.psd_frames, psd_frame_capacity_);
    if (frames < m.psd_frames) ++psd_overflows_;
    chain_.process(m.psd_raw, frames, tick_psd_);
  }
  if (m.psd_amplitude != nullptr && m.psd_led != nullptr && m.psd_time != nullptr) {
    const std::size_t slots = std::min(m.psd_slots, psd_slot_capacity_);
    if (slots < m.psd_slots) ++psd_overflows_;
    for (std::size_t k = 0; k < slots; ++k) {
      const std::array<double, 4> amplitude{{m.psd_amplitude[4 * k], m.psd_amplitude[4 * k + 1],
                                             m.psd_amplitude[4 * k + 2], m.psd_amplitude[4 * k + 3]}};
      double u = 0.0, v = 0.0, intensity = 0.0;
      const std::uint8_t status = position_from_amplitudes(chain_.options(), amplitude, u, v, intensity);
      append_sample(tick_psd_, m.psd_time[k], u, v, intensity, status, m.psd_led[k], amplitude,
                    std::array<double, 4>{});
    }
  }
  out.psd_samples = tick_psd_.size();

  // 5. The best position estimate.
  out.estimate = out.encoder_tool_centre;
  if (position_source_ != nullptr) {
    Eigen::Vector2d estimate;
    if (position_source_->estimate(m, out, tick_psd_, estimate) && estimate.allFinite()) out.estimate = estimate;
  }
  out.has_online_estimate = online_.has_value() && position_source_ == &*online_;
  if (out.has_online_estimate) out.online = online_->last();

  // 6. The follower.
  FollowerInput input;
  input.time = m.time;
  input.force_y = out.force[0];
  input.force_z = out.force[1];
  input.tool_centre_y = out.estimate[0];
  input.tool_centre_z = out.estimate[1];
  out.state = follower_.step(input, out.follower);
  out.velocity = Eigen::Vector2d(out.follower.velocity_y, out.follower.velocity_z);
  const double speed = out.velocity.norm();
  if (speed > o.limits.max_speed) out.velocity *= o.limits.max_speed / speed;

  // 8. Soft limits (checked before the command goes out).
  if (stop_ == ControlStop::none) {
    const SoftLimits& l = o.limits;
    const double y = out.estimate[0], z = out.estimate[1];
    const char* name = nullptr;
    double limit = 0.0, value = 0.0;
    if (ticks_ == 1 && std::abs(y - o.run.start_y) > o.run.start_tolerance) {
      std::snprintf(stop_message_, sizeof(stop_message_),
                    "start position: tool centre y = %.6g m is %.3g m from run.start_y = %.6g m (start_tolerance %.3g m)",
                    y, std::abs(y - o.run.start_y), o.run.start_y, o.run.start_tolerance);
      halt(ControlStop::start_position, out);
    } else if (!(y >= l.y_min) || !(y <= l.y_max) || !(z >= l.z_min) || !(z <= l.z_max)) {
      if (!(y >= l.y_min)) name = "y_min", limit = l.y_min, value = y;
      else if (!(y <= l.y_max)) name = "y_max", limit = l.y_max, value = y;
      else if (!(z >= l.z_min)) name = "z_min", limit = l.z_min, value = z;
      else name = "z_max", limit = l.z_max, value = z;
      std::snprintf(stop_message_, sizeof(stop_message_),
                    "soft limit limits.%s = %.6g m reached (tool centre %c = %.6g m)", name, limit, name[0], value);
      halt(ControlStop::position_limit, out);
    } else {
      for (std::size_t k = 0; k < joints_; ++k) {
        const JointOptions& j = o.joints[k];
        const double q = out.joint_positions[k];
        if (!(q >= j.min) || !(q <= j.max)) {
          const bool low = !(q >= j.min);
          std::snprintf(stop_message_, sizeof(stop_message_),
                        "joint limit joints.%s.%s = %.6g reached (joint at %.6g)", joint_name(o.arm, k),
                        low ? "min" : "max", low ? j.min : j.max, q);
          halt(ControlStop::joint_limit, out);
          break;
        }
      }
      // |F| by hypot only near or past the limit (the squared test below it is conservative).
      const double fy = out.follower.force_y, fz = out.follower.force_z;
      const double clearly_below = 0.999 * l.force_limit;
      const bool below = fy * fy + fz * fz < clearly_below * clearly_below;
      const double force = below ? 0.0 : std::hypot(fy, fz);
      if (stop_ == ControlStop::none && !below && !(force <= l.force_limit)) {
        std::snprintf(stop_message_, sizeof(stop_message_),
                      "soft limit limits.force_limit = %.6g N reached (|F| = %.4g N)", l.force_limit, force);
        halt(ControlStop::force_limit, out);
      }
    }
  }
  if (stop_ == ControlStop::none && is_terminal(out.state)) {
    halt(out.state == FollowerState::done ? ControlStop::end_of_travel : ControlStop::follower, out);
  }
  out.stop = stop_;
  if (stop_ != ControlStop::none) {
    out.velocity.setZero();
    return;  // joint rates stay zero
  }

  // 7. Joint rates: the arm's through the Jacobian, the linear x axis to keep the plane.
  Eigen::Vector2d arm_rates = Eigen::Vector2d::Zero();
  const bool solved = pan_tilt != nullptr
                          ? joint_rates_from_jacobian(pan_tilt->jacobian_from(trig), out.velocity, arm_rates)
                          : joint_rates_from_velocity(*arm_, out.arm_joints, out.velocity, arm_rates);
  if (!solved) arm_rates.setZero();  // singular: hold still
  wire_rates(o, *arm_, pan_tilt != nullptr ? &trig : nullptr, arm_rates, out.joint_positions, out.joint_rates);
}

void wire_joint_rates(const ControllerOptions& o, const Arm& arm, const Eigen::Vector2d& arm_joints,
                      const Eigen::Vector2d& arm_rates, const std::array<double, max_joints>& joint_positions,
                      std::array<double, max_joints>& out) noexcept {
  if (o.arm == ArmType::pan_tilt) {
    const PanTiltArm::Trig trig = PanTiltArm::trig(arm_joints);
    wire_rates(o, arm, &trig, arm_rates, joint_positions, out);
  } else {
    wire_rates(o, arm, nullptr, arm_rates, joint_positions, out);
  }
}


// --- the record -------------------------------------------------------------------------------

namespace {
template <typename T, typename V>
void push_pair(std::vector<T>& values, const V& pair) {
  values.push_back(static_cast<T>(pair[0]));
  values.push_back(static_cast<T>(pair[1]));
}
}  // namespace

void ControllerRecord::append(const Measurement& m, const Command& c, const PsdSamples& tick_psd) {
  joint_count = c.joint_count;
  time.push_back(m.time);
  for (std::size_t k = 0; k < c.joint_count; ++k) {
    encoder_counts.push_back(m.encoder_counts[k]);
    joint_positions.push_back(c.joint_positions[k]);
    joint_rate_command.push_back(c.joint_rates[k]);
  }
  push_pair(force_counts, m.force_counts);
  push_pair(encoder_joints, c.arm_joints);
  push_pair(encoder_tool_centre, c.encoder_tool_centre);
  push_pair(estimate, c.estimate);
  push_pair(force, c.force);
  state.push_back(static_cast<std::uint8_t>(c.state));
  command_velocity.push_back(c.velocity[0]);
  command_velocity.push_back(c.velocity[1]);
  force_tared.push_back(c.follower.force_y);
  force_tared.push_back(c.follower.force_z);
  in_contact.push_back(c.follower.in_contact ? 1 : 0);
  if (c.has_online_estimate) {
    push_pair(estimate_tool_centre, c.online.tool_centre);
    const Eigen::Matrix2d& v = c.online.tool_centre_covariance;
    estimate_covariance.insert(estimate_covariance.end(), {v(0, 0), v(0, 1), v(1, 0), v(1, 1)});
    push_pair(estimate_led, c.online.led);
    push_pair(estimate_gap, c.online.gap);
    estimate_status.push_back(static_cast<std::uint8_t>(c.online.status));
  }
  for (std::size_t k = 0; k < tick_psd.size(); ++k) {
    append_sample(psd, tick_psd.time[k], tick_psd.u[k], tick_psd.v[k], tick_psd.intensity[k], tick_psd.status[k],
                  tick_psd.led[k],
                  {{tick_psd.amplitude[4 * k], tick_psd.amplitude[4 * k + 1], tick_psd.amplitude[4 * k + 2],
                    tick_psd.amplitude[4 * k + 3]}},
                  {{tick_psd.phase[4 * k], tick_psd.phase[4 * k + 1], tick_psd.phase[4 * k + 2],
                    tick_psd.phase[4 * k + 3]}});
  }
}

}  // namespace psdtrace
