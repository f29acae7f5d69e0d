// The follower's tick: tare, approach, the laws of eq. 4-6 and the swapped-axis wall cases,
// transitions with hysteresis and a minimum dwell, safety stops. No allocation, no throw.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "follower/detail/validate.hpp"
#include "psdtrace/follower.hpp"

namespace psdtrace {
namespace {

double clamp_abs(double value, double limit) noexcept {
  return std::min(std::max(value, -limit), limit);
}

}  // namespace

ForceFollower::ForceFollower(const FollowerOptions& options) : options_(options) {
  detail::validate(options_);
  direction_ = static_cast<double>(options_.travel_direction);
  zeroing_samples_ =
      options_.zeroing_duration > 0.0
          ? std::max(1LL, std::llround(options_.zeroing_duration / options_.control_period))
          : 0LL;
  reset();
}

void ForceFollower::reset() noexcept {
  state_ = zeroing_samples_ > 0 ? FollowerState::zeroing : FollowerState::approach;
  stop_reason_ = FollowerStop::none;
  state_entry_time_ = 0.0;
  entry_time_pending_ = true;
  last_time_ = std::numeric_limits<double>::quiet_NaN();
  ticks_ = 0;
  tare_count_ = 0;
  tare_sum_y_ = tare_sum_z_ = 0.0;
  tare_y_ = tare_z_ = 0.0;
  in_contact_ = false;
  supported_ = false;
  lost_pending_ = false;
  lost_since_ = 0.0;
  lost_z_ = 0.0;
  rate_primed_ = false;
  smooth_primed_ = false;
  smooth_y_ = smooth_z_ = smooth_time_ = 0.0;
  previous_force_back_ = 0.0;
  previous_time_ = 0.0;
  force_back_rate_ = 0.0;
  stop_message_[0] = '\0';
}

double ForceFollower::time_in_state() const noexcept {
  if (entry_time_pending_) return 0.0;
  return last_time_ - state_entry_time_;
}

void ForceFollower::enter(FollowerState next, double time) noexcept {
  state_ = next;
  state_entry_time_ = time;
  lost_pending_ = false;
}

void ForceFollower::stop(FollowerState terminal, FollowerStop reason, double time) noexcept {
  enter(terminal, time);
  stop_reason_ = reason;
}

FollowerState ForceFollower::classify(double force_back, double force_z, double rate,
                                      double force_back_reading,
                                      double force_z_reading) const noexcept {
  const FollowerOptions& o = options_;
  // The impacts (a wall ahead, the floor under a falling edge) are decided on the readings:
  // those thresholds are far above the noise and a smoothing delay would only add overshoot.
  const bool wall = force_back_reading >= o.wall_force_threshold ||
                    (o.wall_rate_threshold > 0.0 && rate >= o.wall_rate_threshold &&
                     force_back_reading >= o.uphill_threshold);
  // A falling edge: the support below is gone (Fz ~ 0) and nothing pushes back. Rounding the
  // top corner of a rising wall also gives Fz ~ 0, but with the corner pushing back (F_back > 0).
  // Only a tool that stood on a floor can run off its edge: off the top of a rising wall (the
  // face carried it, no floor since) a loss of force is the crest, and the default law's descent
  // along the travel finds the top surface ahead (pressing back would leave it behind).
  const bool edge = supported_ && force_z <= o.edge_force_threshold && force_back < o.edge_force_threshold;
  switch (state_) {
    case FollowerState::follow:
      if (wall) return FollowerState::wall_rising;
      if (force_back >= o.uphill_threshold) return FollowerState::uphill;
      if (edge) return FollowerState::edge_falling;
      if (force_back <= -o.downhill_threshold) return FollowerState::downhill;
      return FollowerState::follow;
    case FollowerState::uphill:
      if (wall) return FollowerState::wall_rising;
      if (force_back < o.uphill_threshold - o.uphill_hysteresis) return FollowerState::follow;
      return FollowerState::uphill;
    case FollowerState::downhill:
      if (edge) return FollowerState::edge_falling;
      if (force_back > -(o.downhill_threshold - o.downhill_hysteresis)) return FollowerState::follow;
      return FollowerState::downhill;
    case FollowerState::wall_rising:
      if (force_back < o.wall_force_threshold - o.wall_hysteresis) return FollowerState::follow;
      return FollowerState::wall_rising;
    case FollowerState::edge_falling:
      // Landed: Fz back over the exit level and the contact more floor than face (rounding
      // the top corner while pressing back gives Fz > exit level but Fz < -F_back).
      if (force_z_reading > o.edge_force_threshold + o.edge_hysteresis &&
          force_z_reading >= -force_back_reading) {
        return FollowerState::follow;
      }
      return FollowerState::edge_falling;
    default:
      return state_;
  }
}

void ForceFollower::command_for_state(double force_back, double force_z,
                                      FollowerCommand& out) const noexcept {
  const FollowerOptions& o = options_;
  const double s = direction_;
  const double normal = o.gain_normal * (force_z - o.force_setpoint);  // K1z (Fz - Th1Fz)
  double vy = 0.0, vz = 0.0;
  switch (state_) {
    case FollowerState::approach:
      vz = std::max(normal, -o.approach_speed);
      break;
    case FollowerState::follow:  // eq. 4
      vz = normal;
      vy = s * o.travel_speed;
      break;
    case FollowerState::uphill:  // eq. 5
      vz = normal + o.gain_uphill_lift * force_back;
      vy = s * (o.travel_speed - o.gain_uphill_brake * force_back);
      break;
    case FollowerState::downhill:  // eq. 6
      vz = normal;
      vy = -s * o.gain_downhill_advance * force_back;
      break;
    case FollowerState::wall_rising:  // eq. 4 with y and z swapped: press along s, move up
      // Press, never retreat: a retreat reverses the pan joint, whose gear then crosses its
      // backlash gap twice before the tool moves; too much force only stops the advance.
      // (wall_retreat_speed > 0 allows a bounded retreat; 0, the default, presses only.)
      vz = o.travel_speed;
      vy = s * std::max(-o.wall_retreat_speed, o.gain_normal * (o.force_setpoint - force_back));
      break;
    case FollowerState::edge_falling:  // eq. 4 with y and z swapped: press back (-s), move down
      vz = -o.travel_speed;
      vy = -s * o.gain_normal * (force_back + o.force_setpoint);
      break;
    default:  // zeroing and terminal states: at rest
      break;
  }
  out.velocity_y = clamp_abs(vy, o.max_velocity_y);
  out.velocity_z = clamp_abs(vz, o.max_velocity_z);
}

FollowerState ForceFollower::step(const FollowerInput& input, FollowerCommand& out) noexcept {
  const FollowerOptions& o = options_;
  const double time = input.time;
  ++ticks_;
  out = FollowerCommand{};
  if (entry_time_pending_) {
    state_entry_time_ = time;
    entry_time_pending_ = false;
  }
  if (is_terminal(state_)) {
    last_time_ = time;
    out.state = state_;
    return state_;
  }
  if (!(std::isfinite(time) && std::isfinite(input.force_y) && std::isfinite(input.force_z) &&
        std::isfinite(input.tool_centre_y) && std::isfinite(input.tool_centre_z))) {
    if (std::isfinite(time)) last_time_ = time;
    stop(FollowerState::stopped_invalid_input, FollowerStop::invalid_input,
         std::isfinite(time) ? time : last_time_);
    std::snprintf(stop_message_, sizeof stop_message_,
                  "non-finite input at tick %lld (time %g, force %g %g, tool centre %g %g)",
                  static_cast<long long>(ticks_), input.time, input.force_y, input.force_z,
                  input.tool_centre_y, input.tool_centre_z);
    out.state = state_;
    return state_;
  }
  last_time_ = time;

  // Tare: average the readings at rest; the tick that completes it already uses the offsets
  // (and commands the approach, without judging contact before the next reading).
  bool tare_completed = false;
  if (state_ == FollowerState::zeroing) {
    tare_sum_y_ += input.force_y;
    tare_sum_z_ += input.force_z;
    ++tare_count_;
    if (tare_count_ >= zeroing_samples_) {
      tare_y_ = tare_sum_y_ / static_cast<double>(tare_count_);
      tare_z_ = tare_sum_z_ / static_cast<double>(tare_count_);
      rate_primed_ = false;
      smooth_primed_ = false;
      tare_completed = true;
      enter(FollowerState::approach, time);
    }
  }

  const double force_y = input.force_y - tare_y_;
  const double force_z = input.force_z - tare_z_;
  const double force_back = -direction_ * force_y;
  const double magnitude = std::hypot(force_y, force_z);

  // Filtered rate of F_back.
  if (rate_primed_) {
    double dt = time - previous_time_;
    if (!(dt > 0.0)) dt = o.control_period;
    const double raw_rate = (force_back - previous_force_back_) / dt;
    const double alpha =
        o.rate_filter_time_constant > 0.0 ? dt / (o.rate_filter_time_constant + dt) : 1.0;
    force_back_rate_ += alpha * (raw_rate - force_back_rate_);
  } else {
    force_back_rate_ = 0.0;
    rate_primed_ = true;
  }
  previous_force_back_ = force_back;

  // Smoothed forces for the decisions (transitions, contact); the laws use the readings.
  if (smooth_primed_ && o.state_filter_time_constant > 0.0) {
    double dt = time - smooth_time_;
    if (!(dt > 0.0)) dt = o.control_period;
    const double alpha = dt / (o.state_filter_time_constant + dt);
    smooth_y_ += alpha * (force_y - smooth_y_);
    smooth_z_ += alpha * (force_z - smooth_z_);
  } else {  // first reading, or no filter: exactly the reading
    smooth_y_ = force_y;
    smooth_z_ = force_z;
    smooth_primed_ = true;
  }
  smooth_time_ = time;
  previous_time_ = time;
  const double smooth_back = -direction_ * smooth_y_;
  const double smooth_magnitude = std::hypot(smooth_y_, smooth_z_);

  // Contact flag with hysteresis.
  if (smooth_magnitude >= o.contact_threshold) {
    in_contact_ = true;
  } else if (smooth_magnitude < o.contact_threshold - o.contact_hysteresis) {
    in_contact_ = false;
  }

  out.force_y = force_y;
  out.force_z = force_z;
  out.force_back = force_back;
  out.force_back_rate = force_back_rate_;
  out.force_back_smoothed = smooth_back;
  out.force_z_smoothed = smooth_z_;
  out.in_contact = in_contact_;

  if (magnitude > o.force_limit) {
    stop(FollowerState::stopped_force_limit, FollowerStop::force_limit, time);
    std::snprintf(stop_message_, sizeof stop_message_,
                  "force magnitude %.4g N over force_limit %.4g N at time %.6g s (Fy %.4g, Fz %.4g)",
                  magnitude, o.force_limit, time, force_y, force_z);
  } else if (direction_ * (input.tool_centre_y - o.end_y) >= 0.0) {
    stop(FollowerState::done, FollowerStop::end_of_travel, time);
    std::snprintf(stop_message_, sizeof stop_message_,
                  "end of travel: tool_centre_y %.6g m reached end_y %.6g m at time %.6g s", input.tool_centre_y,
                  o.end_y, time);
  } else if (state_ == FollowerState::approach && !tare_completed) {
    if (in_contact_ && o.gain_normal * (force_z - o.force_setpoint) >= -o.approach_speed) {
      enter(FollowerState::follow, time);
      supported_ = true;  // landed from above: the surface carries the tool
    } else if (time - state_entry_time_ >= o.approach_timeout) {
      stop(FollowerState::stopped_approach_timeout, FollowerStop::approach_timeout, time);
      std::snprintf(stop_message_, sizeof stop_message_,
                    "no contact within approach_timeout %.4g s (|F| %.4g N at time %.6g s)",
                    o.approach_timeout, magnitude, time);
    }
  } else if (is_following(state_)) {
    bool stopped = false;
    if (!in_contact_) {
      if (!lost_pending_) {
        lost_pending_ = true;
        lost_since_ = time;
        lost_z_ = input.tool_centre_z;
      } else {
        // Past a falling edge the tool descends free until it meets the face or the floor: that
        // descent is bounded by its depth (a gap crossed after the reversal toward the face
        // takes time, not depth) and, as a backstop, by its own timeout.
        const bool edge = state_ == FollowerState::edge_falling;
        const double lost_for = time - lost_since_;
        const double drop = lost_z_ - input.tool_centre_z;
        const bool too_long = lost_for > (edge ? o.edge_descent_timeout : o.contact_lost_timeout);
        const bool too_deep = edge && drop > o.edge_descent_depth;
        if (too_long || too_deep) {
          stop(FollowerState::stopped_contact_lost, FollowerStop::contact_lost, time);
          if (too_deep) {
            std::snprintf(stop_message_, sizeof stop_message_,
                          "contact lost: descended %.4g m past an edge (> edge_descent_depth %.4g m) at time %.6g s",
                          drop, o.edge_descent_depth, time);
          } else {
            std::snprintf(stop_message_, sizeof stop_message_, "contact lost for %.4g s (> %s %.4g s) at time %.6g s",
                          lost_for, edge ? "edge_descent_timeout" : "contact_lost_timeout",
                          edge ? o.edge_descent_timeout : o.contact_lost_timeout, time);
          }
          stopped = true;
        }
      }
    } else {
      lost_pending_ = false;
    }
    if (!stopped && time - state_entry_time_ >= o.min_state_time) {
      const FollowerState next =
          classify(smooth_back, smooth_z_, force_back_rate_, force_back, force_z);
      if (next != state_) {
        const bool keep_lost = lost_pending_;
        enter(next, time);
        lost_pending_ = keep_lost;  // the contact-lost clock (and depth) run across following states
      }
    }
    // Support from below (what a falling edge needs): set once Fz (smoothed) reaches an edge's
    // landing level, cleared while a wall carries the tool.
    if (state_ == FollowerState::wall_rising) {
      supported_ = false;
    } else if (smooth_z_ > o.edge_force_threshold + o.edge_hysteresis) {
      supported_ = true;
    }
  }

  command_for_state(force_back, force_z, out);
  out.state = state_;
  return state_;
}

}  // namespace psdtrace
