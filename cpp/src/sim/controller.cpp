#include "psdtrace/sim/controller.hpp"

#include <Eigen/LU>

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
  if (psd_frames > 0 && psd_raw != nullptr) chain_.process(psd_raw, psd_frames, record_.psd);
  for (std::size_t k = 0; k < psd_slots; ++k) {
    const std::array<double, 4> amplitude{{psd_amplitude[4 * k], psd_amplitude[4 * k + 1],
                                           psd_amplitude[4 * k + 2], psd_amplitude[4 * k + 3]}};
    double u = 0.0, v = 0.0, intensity = 0.0;
    const std::uint8_t status = position_from_amplitudes(chain_.options(), amplitude, u, v, intensity);
    append_sample(record_.psd, psd_time[k], u, v, intensity, status, psd_led[k], amplitude,
                  std::array<double, 4>{});
  }

  FollowerInput input;
  input.time = time;
  input.force_y = force[0];
  input.force_z = force[1];
  input.tip_y = tip[0];
  input.tip_z = tip[1];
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
