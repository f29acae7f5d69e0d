// Validation of FollowerOptions and the state names.
#include <cmath>
#include <sstream>
#include <string>

#include "psdtrace/error.hpp"
#include "psdtrace/follower.hpp"
#include "follower/detail/validate.hpp"

namespace psdtrace {
namespace {

std::string number(double value) {
  std::ostringstream text;
  text.precision(12);
  text << value;
  return text.str();
}

//! lo <= value < hi
void in_half_open(const char* field, double value, double lo, double hi, const std::string& hi_name) {
  if (!(std::isfinite(value) && value >= lo && value < hi)) {
    check::fail(field, "in [" + number(lo) + ", " + hi_name + " = " + number(hi) + ")", value);
  }
}

void greater_than(const char* field, double value, double bound, const std::string& bound_name) {
  if (!(std::isfinite(value) && value > bound)) {
    check::fail(field, "> " + bound_name + " = " + number(bound) + " and finite", value);
  }
}

void at_most(const char* field, double value, double bound, const std::string& bound_name) {
  if (!(std::isfinite(value) && value <= bound)) {
    check::fail(field, "<= " + bound_name + " = " + number(bound) + " and finite", value);
  }
}

}  // namespace

const char* to_string(FollowerState state) noexcept {
  switch (state) {
    case FollowerState::zeroing: return "zeroing";
    case FollowerState::approach: return "approach";
    case FollowerState::follow: return "follow";
    case FollowerState::uphill: return "uphill";
    case FollowerState::downhill: return "downhill";
    case FollowerState::wall_rising: return "wall_rising";
    case FollowerState::edge_falling: return "edge_falling";
    case FollowerState::done: return "done";
    case FollowerState::stopped_force_limit: return "stopped_force_limit";
    case FollowerState::stopped_contact_lost: return "stopped_contact_lost";
    case FollowerState::stopped_approach_timeout: return "stopped_approach_timeout";
    case FollowerState::stopped_invalid_input: return "stopped_invalid_input";
  }
  return "unknown";
}

bool is_terminal(FollowerState state) noexcept {
  switch (state) {
    case FollowerState::done:
    case FollowerState::stopped_force_limit:
    case FollowerState::stopped_contact_lost:
    case FollowerState::stopped_approach_timeout:
    case FollowerState::stopped_invalid_input:
      return true;
    default:
      return false;
  }
}

bool is_following(FollowerState state) noexcept {
  switch (state) {
    case FollowerState::follow:
    case FollowerState::uphill:
    case FollowerState::downhill:
    case FollowerState::wall_rising:
    case FollowerState::edge_falling:
      return true;
    default:
      return false;
  }
}

namespace detail {

void validate(const FollowerOptions& o) {
  check::positive("control_period", o.control_period);
  if (o.travel_direction != 1 && o.travel_direction != -1) {
    check::fail("travel_direction", "+1 or -1", static_cast<double>(o.travel_direction));
  }
  check::finite("end_y", o.end_y);
  check::positive("force_setpoint", o.force_setpoint);
  check::positive("max_velocity_y", o.max_velocity_y);
  check::positive("max_velocity_z", o.max_velocity_z);
  check::positive("travel_speed", o.travel_speed);
  at_most("travel_speed", o.travel_speed, o.max_velocity_y, "max_velocity_y");
  at_most("travel_speed", o.travel_speed, o.max_velocity_z, "max_velocity_z");
  check::positive("gain_normal", o.gain_normal);
  check::non_negative("gain_uphill_lift", o.gain_uphill_lift);
  check::non_negative("gain_uphill_brake", o.gain_uphill_brake);
  check::positive("gain_downhill_advance", o.gain_downhill_advance);
  check::positive("uphill_threshold", o.uphill_threshold);
  in_half_open("uphill_hysteresis", o.uphill_hysteresis, 0.0, o.uphill_threshold, "uphill_threshold");
  check::positive("downhill_threshold", o.downhill_threshold);
  in_half_open("downhill_hysteresis", o.downhill_hysteresis, 0.0, o.downhill_threshold,
               "downhill_threshold");
  greater_than("wall_force_threshold", o.wall_force_threshold, o.uphill_threshold, "uphill_threshold");
  check::non_negative("wall_rate_threshold", o.wall_rate_threshold);
  check::non_negative("wall_retreat_speed", o.wall_retreat_speed);
  at_most("wall_retreat_speed", o.wall_retreat_speed, o.max_velocity_y, "max_velocity_y");
  in_half_open("wall_hysteresis", o.wall_hysteresis, 0.0, o.wall_force_threshold,
               "wall_force_threshold");
  // Eq. 5 stops the travel where F_back = travel_speed / gain_uphill_brake: that must lie above
  // the wall threshold, or the tool stalls at the foot of a wall without entering wall_rising.
  if (!(o.gain_uphill_brake * o.wall_force_threshold < o.travel_speed)) {
    check::fail("gain_uphill_brake",
                "< travel_speed / wall_force_threshold = " +
                    number(o.travel_speed / o.wall_force_threshold) +
                    " (eq. 5 would stop the travel before the wall state is reached)",
                o.gain_uphill_brake);
  }
  in_half_open("edge_force_threshold", o.edge_force_threshold, 0.0, o.force_setpoint, "force_setpoint");
  check::non_negative("edge_hysteresis", o.edge_hysteresis);
  at_most("edge_hysteresis", o.edge_hysteresis, o.force_setpoint - o.edge_force_threshold,
          "force_setpoint - edge_force_threshold");
  check::non_negative("rate_filter_time_constant", o.rate_filter_time_constant);
  check::non_negative("state_filter_time_constant", o.state_filter_time_constant);
  check::non_negative("min_state_time", o.min_state_time);
  check::positive("approach_speed", o.approach_speed);
  at_most("approach_speed", o.approach_speed, o.max_velocity_z, "max_velocity_z");
  check::positive("approach_timeout", o.approach_timeout);
  check::positive("contact_threshold", o.contact_threshold);
  in_half_open("contact_threshold", o.contact_threshold, 0.0, o.force_setpoint, "force_setpoint");
  in_half_open("contact_hysteresis", o.contact_hysteresis, 0.0, o.contact_threshold,
               "contact_threshold");
  check::positive("contact_lost_timeout", o.contact_lost_timeout);
  check::positive("edge_descent_timeout", o.edge_descent_timeout);
  check::positive("edge_descent_depth", o.edge_descent_depth);
  check::non_negative("zeroing_duration", o.zeroing_duration);
  greater_than("force_limit", o.force_limit, o.force_setpoint, "force_setpoint");
  greater_than("force_limit", o.force_limit, o.wall_force_threshold, "wall_force_threshold");
}

}  // namespace detail
}  // namespace psdtrace
