#pragma once
//! The force follower of the paper (section III, eq. 4-6) as a state machine driven one
//! control tick at a time: tare (zeroing) -> approach (safe impact) -> following, with the
//! default law (eq. 4), the uphill law (eq. 5), the downhill law (eq. 6) and the two ~90 deg
//! cases with the y and z axes swapped (rising wall, falling edge); safety stops.
//!
//! Sign conventions (ARCHITECTURE.md section 3): forces are those the surface exerts on the tool, in
//! robot axes: Fz > 0 when the surface below pushes up. The travel direction is
//! s = travel_direction (+1 toward +y, -1 toward -y as in the paper). The follower works with
//! the resisting force along the travel
//!     F_back = -s * Fy      (> 0 when a rising slope ahead pushes back against the motion),
//! which is the paper's Fy for s = -1. With V = travel_speed (the paper's |Speed_y|):
//!   follow       (eq. 4)  zdot = K1z (Fz - Th1Fz)                 ydot = s V
//!   uphill       (eq. 5)  zdot = K1z (Fz - Th1Fz) + K2z F_back     ydot = s (V - Ky_up F_back)
//!   downhill     (eq. 6)  zdot = K1z (Fz - Th1Fz)                 ydot = -s Ky_down F_back
//!   wall_rising  (eq. 4, axes swapped) zdot = +V                   ydot = s max(-R, K1z (Th1Fz - F_back))
//!                (R = wall_retreat_speed, 0 by default: press only, as a retreat would reverse
//!                the joint across its gear's backlash gap)
//!   edge_falling (eq. 4, axes swapped) zdot = -V                   ydot = -s K1z (F_back + Th1Fz)
//! For s = -1 these are exactly eq. 4-6 with Speed_y = -V and Ky = Ky_up = Ky_down
//! (ydot = Speed_y + Ky Fy and ydot = Ky Fy). Every command is then clamped to
//! |ydot| <= max_velocity_y, |zdot| <= max_velocity_z. The laws use the tared readings; the
//! transitions use them low-passed by state_filter_time_constant, with hysteresis and a
//! minimum dwell, except the impacts (wall entry, edge exit), decided on the readings.
//! A falling edge needs a floor that carried the tool (Fz at an edge's landing level since the
//! last wall): a loss of force off the top of a rising wall is a crest, where the default law
//! descends along the travel onto the top. Out of contact past an edge the free descent ends
//! (stopped_contact_lost) edge_descent_depth below where contact was lost, or after
//! edge_descent_timeout; any other loss after contact_lost_timeout.

#include <cstdint>

namespace psdtrace {

enum class FollowerState : std::uint8_t {
  zeroing,                   //!< at rest out of contact, averaging the force readings (tare)
  approach,                  //!< moving down at <= approach_speed until contact (safe impact)
  follow,                    //!< default law, eq. 4
  uphill,                    //!< F_back above uphill_threshold: eq. 5
  downhill,                  //!< F_back below -downhill_threshold: eq. 6
  wall_rising,               //!< ~90 deg rising wall: press along the travel, move up
  edge_falling,              //!< ~90 deg falling edge (Fz ~ 0 after a floor carried the tool): press back, move down
  done,                      //!< end of travel reached (tool_centre_y past end_y)
  stopped_force_limit,       //!< |F| above force_limit
  stopped_contact_lost,      //!< out of contact longer than contact_lost_timeout
  stopped_approach_timeout,  //!< no contact within approach_timeout
  stopped_invalid_input,     //!< a non-finite input value
};

//! Lower-case name of a state ("wall_rising", ...); never null.
const char* to_string(FollowerState state) noexcept;
//! done or one of the stopped_* states: the follower commands zero velocity until reset().
bool is_terminal(FollowerState state) noexcept;
//! follow, uphill, downhill, wall_rising or edge_falling (in contact with the contour).
bool is_following(FollowerState state) noexcept;

//! Every gain and threshold of the follower. Paper names in brackets.
struct FollowerOptions {
  double control_period = 1.0e-3;        //!< nominal control tick [s] (rate filter fallback, tare length)
  int travel_direction = -1;             //!< s: +1 travel toward +y, -1 toward -y (the paper's runs)
  double end_y = -0.10;                  //!< end of travel [m]: done once s*(tool_centre_y - end_y) >= 0
  double force_setpoint = 1.5;           //!< [Th1Fz] desired normal contact force [N]
  double travel_speed = 0.0075;          //!< [|Speed_y|] tangential travel speed [m/s]
  double gain_normal = 0.01;             //!< [K1z] normal velocity per N of force error [m/(s*N)]
  double gain_uphill_lift = 0.005;       //!< [K2z] extra zdot per N of F_back, eq. 5 [m/(s*N)]
  double gain_uphill_brake = 0.003;      //!< [Ky of eq. 5] ydot slow-down per N of F_back [m/(s*N)]; < travel_speed / wall_force_threshold
  double gain_downhill_advance = 0.0087; //!< [Ky of eq. 6] ydot per N of -F_back [m/(s*N)]
  double uphill_threshold = 0.5;         //!< enter uphill when F_back >= this [N]
  double uphill_hysteresis = 0.2;        //!< leave uphill when F_back < threshold - this [N]
  double downhill_threshold = 0.4;       //!< enter downhill when F_back <= -this [N]
  double downhill_hysteresis = 0.2;      //!< leave downhill when F_back > -(threshold - this) [N]
  double wall_force_threshold = 2.0;     //!< enter wall_rising when F_back >= this [N]
  double wall_rate_threshold = 50.0;     //!< ... or dF_back/dt >= this with F_back >= uphill_threshold [N/s]; 0 = off
  double wall_hysteresis = 1.5;          //!< leave wall_rising when F_back < wall_force_threshold - this [N]
  double wall_retreat_speed = 0.0;       //!< largest retreat along -s in wall_rising [m/s]; 0 = press only (backlash)
  double edge_force_threshold = 0.3;     //!< enter edge_falling when Fz <= this (from follow/downhill) [N]
  double edge_hysteresis = 0.6;          //!< leave edge_falling when Fz > edge_force_threshold + this and Fz >= -F_back [N]
  double rate_filter_time_constant = 0.01; //!< first-order low-pass on dF_back/dt [s]; 0 = raw difference
  double state_filter_time_constant = 0.01; //!< low-pass on the forces that decide transitions and contact (not on the laws, the force limit, wall entry and edge exit) [s]; 0 = off
  double min_state_time = 0.01;          //!< dwell in a following state before the next change [s]
  double max_velocity_y = 0.02;          //!< |ydot| limit on every command [m/s]
  double max_velocity_z = 0.02;          //!< |zdot| limit on every command [m/s]
  double approach_speed = 0.002;         //!< descent speed limit while seeking contact [m/s]
  double approach_timeout = 60.0;        //!< no contact after this long in approach -> stop [s]
  double contact_threshold = 0.2;        //!< in contact when |F| >= this [N]
  double contact_hysteresis = 0.1;       //!< out of contact when |F| < contact_threshold - this [N]
  double contact_lost_timeout = 0.5;     //!< out of contact this long while following -> stop [s]
  double edge_descent_timeout = 20.0;    //!< the same in edge_falling: the free descent past an edge [s] (a backstop: edge_descent_depth ends it first at travel speed)
  double edge_descent_depth = 0.1;       //!< out of contact in edge_falling and this far below where contact was lost -> stop [m]
  double zeroing_duration = 0.1;         //!< tare: force readings averaged at rest [s]; 0 = no tare
  double force_limit = 10.0;             //!< |F| above this -> stop [N]
};

//! One control tick's measurements.
struct FollowerInput {
  double time = 0.0;           //!< [s], non-decreasing from tick to tick
  double force_y = 0.0;        //!< measured force on the tool along y, robot axes [N]
  double force_z = 0.0;        //!< measured force on the tool along z, robot axes [N]
  double tool_centre_y = 0.0;  //!< the tool centre as the controller estimates it [m]
  double tool_centre_z = 0.0;  //!< the tool centre as the controller estimates it [m]
};

//! One control tick's output: the Cartesian velocity command and what it was computed from.
struct FollowerCommand {
  double velocity_y = 0.0;    //!< commanded ydot [m/s]
  double velocity_z = 0.0;    //!< commanded zdot [m/s]
  FollowerState state = FollowerState::zeroing;  //!< state after this tick (the law used)
  double force_y = 0.0;       //!< tared Fy [N]
  double force_z = 0.0;       //!< tared Fz [N]
  double force_back = 0.0;    //!< F_back = -s * Fy [N]
  double force_back_rate = 0.0;  //!< filtered dF_back/dt [N/s]
  double force_back_smoothed = 0.0;  //!< F_back low-passed by state_filter_time_constant [N]
  double force_z_smoothed = 0.0;     //!< Fz low-passed by state_filter_time_constant [N]
  bool in_contact = false;    //!< contact flag (with hysteresis)
};

//! Why the follower stopped (the controller's ControlStop says why the run stopped; the serial
//! protocol's Stop message carries the device's own stop reason, psdtrace_stop_reason).
enum class FollowerStop : std::uint8_t {
  none,
  end_of_travel,
  force_limit,
  contact_lost,
  approach_timeout,
  invalid_input,
};
//! The old name of FollowerStop (kept for one release).
using StopReason [[deprecated("use FollowerStop")]] = FollowerStop;

class ForceFollower {
 public:
  //! Validates every field; throws InvalidArgument naming the field and the allowed range.
  explicit ForceFollower(const FollowerOptions& options);

  //! One control tick: updates the state from `input` and writes the velocity command for the
  //! new state into `out`. Never throws, never allocates. Returns out.state.
  FollowerState step(const FollowerInput& input, FollowerCommand& out) noexcept;

  //! Back to the first state (zeroing, or approach when zeroing_duration is 0), tare cleared.
  void reset() noexcept;

  const FollowerOptions& options() const noexcept { return options_; }
  FollowerState state() const noexcept { return state_; }
  double tare_offset_y() const noexcept { return tare_y_; }  //!< [N], subtracted from force_y
  double tare_offset_z() const noexcept { return tare_z_; }  //!< [N], subtracted from force_z
  //! Time since the current state was entered, at the last tick [s].
  double time_in_state() const noexcept;
  //! Time of the last tick [s] (NaN before the first).
  double last_time() const noexcept { return last_time_; }
  //! Ticks processed since construction or reset().
  std::int64_t ticks() const noexcept { return ticks_; }
  FollowerStop stop_reason() const noexcept { return stop_reason_; }
  //! Human-readable reason of a terminal state with the values that caused it ("" otherwise).
  const char* stop_message() const noexcept { return stop_message_; }

 private:
  void enter(FollowerState next, double time) noexcept;
  void stop(FollowerState terminal, FollowerStop reason, double time) noexcept;
  FollowerState classify(double force_back, double force_z, double rate,
                         double force_back_reading, double force_z_reading) const noexcept;
  void command_for_state(double force_back, double force_z, FollowerCommand& out) const noexcept;

  FollowerOptions options_;
  double direction_ = -1.0;
  long long zeroing_samples_ = 0;
  // State.
  FollowerState state_ = FollowerState::zeroing;
  FollowerStop stop_reason_ = FollowerStop::none;
  double state_entry_time_ = 0.0;
  bool entry_time_pending_ = true;  // the first tick defines the entry time
  double last_time_ = 0.0;  // NaN until the first tick (set by reset())
  std::int64_t ticks_ = 0;
  // Tare.
  long long tare_count_ = 0;
  double tare_sum_y_ = 0.0, tare_sum_z_ = 0.0;
  double tare_y_ = 0.0, tare_z_ = 0.0;
  // Contact and rate.
  bool in_contact_ = false;
  bool supported_ = false;  // a floor carried the tool since the last wall (edge_falling possible)
  bool lost_pending_ = false;
  double lost_since_ = 0.0;
  double lost_z_ = 0.0;  // tool_centre_z when contact was lost
  bool rate_primed_ = false;
  double previous_force_back_ = 0.0;
  double previous_time_ = 0.0;
  double force_back_rate_ = 0.0;
  bool smooth_primed_ = false;
  double smooth_y_ = 0.0, smooth_z_ = 0.0, smooth_time_ = 0.0;
  char stop_message_[160] = {0};
};

}  // namespace psdtrace
