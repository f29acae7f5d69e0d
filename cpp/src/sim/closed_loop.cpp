#include "psdtrace/sim/closed_loop.hpp"

#include <algorithm>
#include <cmath>

#include "psdtrace/error.hpp"

namespace psdtrace {
namespace {

template <typename T, typename V>
void push_pair(std::vector<T>& values, const V& pair) {
  values.push_back(static_cast<T>(pair[0]));
  values.push_back(static_cast<T>(pair[1]));
}

// Highest contour point under the tool's footprint at y (|y_point - y| <= radius).
double highest_under(const Contour& contour, double y, double radius) {
  double highest = -INFINITY;
  for (const Eigen::Vector2d& point : contour.points()) {
    if (std::abs(point[0] - y) <= radius) highest = std::max(highest, point[1]);
  }
  if (!std::isfinite(highest)) {  // no vertex under the footprint: the segment's height there
    highest = contour.closest(Eigen::Vector2d(y, 1.0)).closest_point[1];
  }
  return highest;
}

}  // namespace

void validate(const ClosedLoopOptions& o) {
  check::finite("start_y", o.start_y);
  check::positive("start_clearance", o.start_clearance);
  check::positive("max_duration", o.max_duration);
  check::finite("gap_position_pan", o.gap_position_pan);
  check::finite("gap_position_tilt", o.gap_position_tilt);
}

ClosedLoop::ClosedLoop(const PlantOptions& plant, const Contour& contour, const FollowerOptions& follower,
                       const ClosedLoopOptions& options)
    : options_((validate(options), options)),
      plant_(plant, contour),
      follower_(follower),
      chain_(plant_.chain_options()) {
  if (std::abs(follower.control_period * plant.control_rate - 1.0) > 1e-9) {
    check::fail("follower.control_period", "1 / control_rate = " + std::to_string(1.0 / plant.control_rate),
                follower.control_period);
  }
  const double radius = plant.contact.tool_radius;
  start_ = Eigen::Vector2d(options_.start_y,
                           highest_under(contour, options_.start_y, radius) + radius + options_.start_clearance);
  plant_.reset_at(start_, Eigen::Vector2d(options_.gap_position_pan, options_.gap_position_tilt));
  max_ticks_ = static_cast<std::size_t>(std::ceil(options_.max_duration * plant.control_rate));
}

std::size_t ClosedLoop::advance(std::size_t ticks) {
  std::size_t done = 0;
  while (done < ticks && !finished_) {
    tick();
    ++done;
  }
  return done;
}

void ClosedLoop::tick() {
  plant_.step(command_, frame_, truth_);

  // The controller's view: encoders, forward kinematics, force in robot axes.
  const Eigen::Vector2d joints = plant_.encoder_joint_angles(frame_.encoder_counts);
  const Eigen::Vector2d tip = plant_.arm().forward(joints);
  const Eigen::Vector2d force = plant_.force_in_robot_axes(frame_.force_counts, joints);

  // The PSD chain on this tick's samples (or the fast model's demodulated slots).
  if (plant_.options().fast_psd) {
    const PsdChainOptions& chain = chain_.options();
    for (std::size_t k = 0; k < frame_.psd_led.size(); ++k) {
      const std::array<double, 4> amplitude{{frame_.psd_amplitude[4 * k], frame_.psd_amplitude[4 * k + 1],
                                             frame_.psd_amplitude[4 * k + 2], frame_.psd_amplitude[4 * k + 3]}};
      double u = 0.0, v = 0.0, intensity = 0.0;
      const std::uint8_t status = position_from_amplitudes(chain, amplitude, u, v, intensity);
      append_sample(record_.psd, frame_.psd_time[k], u, v, intensity, status, frame_.psd_led[k], amplitude,
                    std::array<double, 4>{});
    }
  } else {
    chain_.process(frame_.psd_raw.data(), frame_.psd_raw.size() / 4, record_.psd);
    if (options_.record_raw_psd) {
      record_.psd_raw.insert(record_.psd_raw.end(), frame_.psd_raw.begin(), frame_.psd_raw.end());
    }
  }

  FollowerInput input;
  input.time = frame_.time;
  input.force_y = force[0];
  input.force_z = force[1];
  input.tip_y = tip[0];
  input.tip_z = tip[1];
  FollowerCommand command;
  const FollowerState state = follower_.step(input, command);
  Eigen::Vector2d rates = Eigen::Vector2d::Zero();
  if (!joint_rates_from_velocity(plant_.arm(), joints, Eigen::Vector2d(command.velocity_y, command.velocity_z),
                                 rates)) {
    rates.setZero();  // singular: hold still
  }
  command_ = rates;

  record_.time.push_back(frame_.time);
  push_pair(record_.encoder_counts, frame_.encoder_counts);
  push_pair(record_.force_counts, frame_.force_counts);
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
  push_pair(record_.true_tip, truth_.tool_centre);
  push_pair(record_.true_joints, truth_.joints);
  push_pair(record_.true_force, truth_.contact_force);
  push_pair(record_.true_contact_point, truth_.contact_point);
  push_pair(record_.true_contact_normal, truth_.contact_normal);
  record_.true_in_contact.push_back(truth_.in_contact ? 1 : 0);
  push_pair(record_.true_led, truth_.led_position);
  record_.true_tool_angle.push_back(truth_.tool_angle);

  if (is_terminal(state)) {
    finished_ = true;
    end_reason_ = state == FollowerState::done ? "end of travel" : follower_.stop_message();
  } else if (record_.time.size() >= max_ticks_) {
    finished_ = true;
    end_reason_ = "max_duration reached";
  }
}

}  // namespace psdtrace
