#include "psdtrace/sim/controller.hpp"

#include <cmath>

#include <Eigen/LU>

#include "psdtrace/error.hpp"

#include "psdtrace/sim/force_sensor.hpp"
#include "psdtrace/sim/psd_camera.hpp"

namespace psdtrace {
namespace {

template <typename T, typename V>
void push_pair(std::vector<T>& values, const V& pair) {
  values.push_back(static_cast<T>(pair[0]));
  values.push_back(static_cast<T>(pair[1]));
}

}  // namespace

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

void Controller::use_estimator(const CubicMap& calibration, const OnlineEstimatorOptions& options,
                               PositionReference reference) {
  if (record_.size() > 0) throw InvalidArgument("use_estimator must be called before the first tick");
  estimator_.emplace(plant_.arm, options);
  calibration_ = calibration;
  reference_ = reference;
}

Controller::Controller(const PlantOptions& plant, const FollowerOptions& follower)
    : plant_((validate(plant), plant)),
      arm_(plant.arm),
      follower_(follower),
      chain_(PsdCamera(plant.camera).chain_options()),
      force_lsb_(ForceSensor(plant.force_sensor).lsb()) {
  validate(plant_.pan);
  validate(plant_.tilt);
}

Eigen::Vector2d Controller::step(const PlantFrame& frame) {
  return step(frame.time, frame.encoder_counts, frame.force_counts, frame.psd_raw.data(), frame.psd_raw.size() / 4,
              frame.psd_amplitude.data(), frame.psd_led.data(), frame.psd_time.data(), frame.psd_led.size());
}

Eigen::Vector2d Controller::step(double time, const std::array<std::int64_t, 2>& encoder_counts,
                                 const std::array<std::int32_t, 2>& force_counts, const std::int16_t* psd_raw,
                                 std::size_t psd_frames, const double* psd_amplitude, const std::int32_t* psd_led,
                                 const double* psd_time, std::size_t psd_slots) {
  // Encoders -> joint angles -> tip; force counts -> sensor frame -> robot axes.
  const Eigen::Vector2d joints(
      encoder_counts_to_joint_angle(static_cast<double>(encoder_counts[0]),
                                    plant_.pan.encoder_counts_per_revolution, plant_.pan.gear_ratio),
      encoder_counts_to_joint_angle(static_cast<double>(encoder_counts[1]),
                                    plant_.tilt.encoder_counts_per_revolution, plant_.tilt.gear_ratio));
  const Eigen::Vector2d tip = arm_.forward(joints);
  const Eigen::Vector2d sensed(force_lsb_ * force_counts[0], force_lsb_ * force_counts[1]);
  const Eigen::Vector2d force = arm_.sensor_axes(joints).transpose().inverse() * sensed;  // F_s = A^T F

  // The PSD chain on this tick's samples, or the demodulated slots.
  const std::size_t first_sample = record_.psd.size();
  if (psd_frames > 0 && psd_raw != nullptr) chain_.process(psd_raw, psd_frames, record_.psd);
  for (std::size_t k = 0; k < psd_slots; ++k) {
    const std::array<double, 4> amplitude{{psd_amplitude[4 * k], psd_amplitude[4 * k + 1],
                                           psd_amplitude[4 * k + 2], psd_amplitude[4 * k + 3]}};
    double u = 0.0, v = 0.0, intensity = 0.0;
    const std::uint8_t status = position_from_amplitudes(chain_.options(), amplitude, u, v, intensity);
    append_sample(record_.psd, psd_time[k], u, v, intensity, status, psd_led[k], amplitude,
                  std::array<double, 4>{});
  }

  // The online estimate: the encoders, then every new sample of the tool LED through the map.
  Eigen::Vector2d position = tip;
  if (estimator_) {
    estimator_->tick(time, joints);
    const PsdSamples& psd = record_.psd;
    for (std::size_t i = first_sample; i < psd.size(); ++i) {
      Eigen::Vector2d led(NAN, NAN);
      const bool valid = psd.valid[i] != 0;
      if (valid) calibration_.evaluate(psd.u[i], psd.v[i], led[0], led[1]);
      estimator_->update(psd.time[i], led, psd.intensity[i], valid, psd.led[i]);
    }
    estimator_->estimate(estimate_);
    if (reference_ == PositionReference::estimate) position = estimate_.tool_centre;
    push_pair(record_.estimate_tool_centre, estimate_.tool_centre);
    const Eigen::Matrix2d& c = estimate_.tool_centre_covariance;
    record_.estimate_covariance.insert(record_.estimate_covariance.end(), {c(0, 0), c(0, 1), c(1, 0), c(1, 1)});
    push_pair(record_.estimate_led, estimate_.led);
    push_pair(record_.estimate_gap, estimate_.gap);
    record_.estimate_status.push_back(static_cast<std::uint8_t>(estimate_.status));
  }

  FollowerInput input;
  input.time = time;
  input.force_y = force[0];
  input.force_z = force[1];
  input.tip_y = position[0];
  input.tip_z = position[1];
  FollowerCommand command;
  const FollowerState state = follower_.step(input, command);
  Eigen::Vector2d rates = Eigen::Vector2d::Zero();
  if (!joint_rates_from_velocity(arm_, joints, Eigen::Vector2d(command.velocity_y, command.velocity_z), rates)) {
    rates.setZero();  // singular: hold still
  }

  record_.time.push_back(time);
  push_pair(record_.encoder_counts, encoder_counts);
  push_pair(record_.force_counts, force_counts);
  push_pair(record_.encoder_joints, joints);
  push_pair(record_.encoder_tip, tip);
  push_pair(record_.force, force);
  record_.state.push_back(static_cast<std::uint8_t>(state));
  record_.command_velocity.push_back(command.velocity_y);
  record_.command_velocity.push_back(command.velocity_z);
  push_pair(record_.joint_rate_command, rates);
  record_.force_tared.push_back(command.force_y);
  record_.force_tared.push_back(command.force_z);
  record_.in_contact.push_back(command.in_contact ? 1 : 0);
  return rates;
}

}  // namespace psdtrace
