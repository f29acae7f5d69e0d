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

// Highest point of the contour under the tool's footprint [y - radius, y + radius]: its
// vertices there and its height (segments crossing the footprint, interpolated) at the edges.
double highest_under(const Contour& contour, double y, double radius) {
  const auto& points = contour.points();
  double highest = -INFINITY;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector2d& a = points[i];
    if (std::abs(a[0] - y) <= radius) highest = std::max(highest, a[1]);
    if (i + 1 == points.size()) break;
    const Eigen::Vector2d& b = points[i + 1];
    for (double edge : {y - radius, y + radius}) {
      if ((a[0] - edge) * (b[0] - edge) <= 0.0 && a[0] != b[0]) {
        highest = std::max(highest, a[1] + (b[1] - a[1]) * (edge - a[0]) / (b[0] - a[0]));
      }
    }
  }
  return std::isfinite(highest) ? highest : contour.closest(Eigen::Vector2d(y, 0.0)).closest_point[1];
}

// Room for `ticks` ticks in every per-tick column up front: the record is appended to every
// tick, and growing ~30 vectors by doubling copied each of them log2(N) times. A long
// max_duration reserves at most kReservedTicks (address space only; pages are touched as written).
constexpr std::size_t kReservedTicks = std::size_t{1} << 18;  // 262 s at 1 kHz

void reserve_records(std::size_t ticks, std::size_t joints, std::size_t slots_per_tick, bool online,
                     ControllerRecord& record, ClosedLoopTruth& truth) {
  const std::size_t n = std::min(ticks, kReservedTicks);
  record.time.reserve(n);
  record.encoder_counts.reserve(joints * n);
  record.joint_positions.reserve(joints * n);
  record.joint_rate_command.reserve(joints * n);
  record.force_counts.reserve(2 * n);
  for (auto* pair : {&record.encoder_joints, &record.encoder_tool_centre, &record.estimate, &record.force,
                     &record.command_velocity, &record.force_tared}) {
    pair->reserve(2 * n);
  }
  record.state.reserve(n);
  record.in_contact.reserve(n);
  if (online) {
    record.estimate_tool_centre.reserve(2 * n);
    record.estimate_covariance.reserve(4 * n);
    record.estimate_led.reserve(2 * n);
    record.estimate_gap.reserve(2 * n);
    record.estimate_status.reserve(n);
  }
  record.psd.reserve(slots_per_tick * n);
  for (auto* pair : {&truth.tool_centre, &truth.joints, &truth.force, &truth.contact_point, &truth.contact_normal, &truth.led}) {
    pair->reserve(2 * n);
  }
  truth.in_contact.reserve(n);
  truth.tool_angle.reserve(n);
  truth.linear_x.reserve(n);
  truth.plane_error.reserve(n);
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
    : ClosedLoop(plant, contour,
                 [&] {
                   if (std::abs(follower.control_period * plant.control_rate - 1.0) > 1e-9) {
                     check::fail("follower.control_period",
                                 "1 / control_rate = " + std::to_string(1.0 / plant.control_rate),
                                 follower.control_period);
                   }
                   return nominal_controller_options(plant, follower, options.start_y, options.max_duration);
                 }(),
                 options) {}

ClosedLoop::ClosedLoop(const PlantOptions& plant, const Contour& contour, const ControllerOptions& controller,
                       const ClosedLoopOptions& options)
    : options_((validate(options), options)),
      plant_(plant, contour),
      controller_(controller) {
  if (std::abs(controller.run.control_rate - plant.control_rate) > 1e-9 * plant.control_rate) {
    check::fail("run.control_rate", "the plant's control_rate = " + std::to_string(plant.control_rate),
                controller.run.control_rate);
  }
  if (controller.arm != ArmType::pan_tilt) {
    check::fail("robot.arm", "pan_tilt (the simulated plant is the paper's arm)", static_cast<double>(controller.arm));
  }
  const FollowerOptions& follower = controller.follower;
  if (!(follower.travel_direction * (follower.end_y - options_.start_y) > 0.0)) {
    check::fail("start_y",
                std::string(follower.travel_direction > 0 ? "< end_y = " : "> end_y = ") +
                    std::to_string(follower.end_y) + " m (the tool travels toward " +
                    (follower.travel_direction > 0 ? "+y" : "-y") + "; a run from start_y to end_y must have length)",
                options_.start_y);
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
  if (record_.size() == 0) {  // the first tick: use_estimator has been called or not by now
    const PsdChainOptions chain = plant_.chain_options();
    const double slots_per_tick = chain.sample_rate / chain.samples_per_slot / plant_.options().control_rate;
    reserve_records(max_ticks_, 3, static_cast<std::size_t>(std::ceil(slots_per_tick)),
                    controller_.estimator() != nullptr, record_, truth_record_);
    if (options_.record_raw_psd && !plant_.options().fast_psd) {
      truth_record_.psd_raw.reserve(4 * static_cast<std::size_t>(plant_.raw_frames_per_tick()) *
                                    std::min(max_ticks_, kReservedTicks));
    }
  }
  plant_.step(command_, frame_, truth_);
  Measurement& m = measurement_;
  m.time = frame_.time;
  m.joint_count = 3;
  m.encoder_counts = frame_.encoder_counts;
  m.force_counts = frame_.force_counts;
  m.psd_raw = frame_.psd_raw.empty() ? nullptr : frame_.psd_raw.data();
  m.psd_frames = frame_.psd_raw.size() / 4;
  m.psd_slots = frame_.psd_led.size();
  m.psd_amplitude = m.psd_slots ? frame_.psd_amplitude.data() : nullptr;
  m.psd_led = m.psd_slots ? frame_.psd_led.data() : nullptr;
  m.psd_time = m.psd_slots ? frame_.psd_time.data() : nullptr;
  controller_.step(m, tick_command_);
  record_.append(m, tick_command_, controller_.tick_psd());
  command_ = Eigen::Vector3d(tick_command_.joint_rates[0], tick_command_.joint_rates[1], tick_command_.joint_rates[2]);
  if (options_.record_raw_psd) {
    truth_record_.psd_raw.insert(truth_record_.psd_raw.end(), frame_.psd_raw.begin(), frame_.psd_raw.end());
  }
  push_pair(truth_record_.tool_centre, truth_.tool_centre);
  push_pair(truth_record_.joints, truth_.joints);
  push_pair(truth_record_.force, truth_.contact_force);
  push_pair(truth_record_.contact_point, truth_.contact_point);
  push_pair(truth_record_.contact_normal, truth_.contact_normal);
  truth_record_.in_contact.push_back(truth_.in_contact ? 1 : 0);
  push_pair(truth_record_.led, truth_.led_position);
  truth_record_.tool_angle.push_back(truth_.tool_angle);
  truth_record_.linear_x.push_back(truth_.linear_x);
  truth_record_.plane_error.push_back(truth_.plane_error);

  if (controller_.finished()) {
    finished_ = true;
    end_reason_ = controller_.stop() == ControlStop::end_of_travel ? "end of travel" : controller_.stop_message();
  } else if (record_.size() >= max_ticks_) {
    finished_ = true;
    end_reason_ = "max_duration reached";
  }
}

}  // namespace psdtrace
