// ForceFollower: each transition from constructed force inputs, the laws of eq. 4-6 against a
// reference written here, hysteresis under seeded noise, safety stops, the +y/-y mirror, bad
// options, and no allocation in step().
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <new>
#include <random>
#include <string>
#include <vector>

#include "psdtrace/error.hpp"
#include "psdtrace/follower.hpp"

// Counting allocator (test_allocation_counter.cpp): step() must not allocate.
#include "allocation_counter.hpp"
#define g_allocations psdtrace_test_allocations

namespace psdtrace {
namespace {

using S = FollowerState;
}  // namespace
// Readable state names in failure messages.
inline void PrintTo(FollowerState state, std::ostream* os) { *os << to_string(state); }
namespace {

// Drives a follower tick by tick with forces given as (F_back, Fz) in the travel frame, so the
// same script serves both travel directions: Fy = -s * F_back.
struct Driver {
  explicit Driver(const FollowerOptions& o) : options(o), follower(o) {}
  FollowerOptions options;
  ForceFollower follower;
  FollowerCommand out;
  double time = 0.0;
  std::vector<S> states;

  S tick(double force_back, double force_z) {
    const double s = options.travel_direction;
    // The tip stays 0.15 m before end_y: never the end of travel here.
    follower.step({time, -s * force_back, force_z, tip_y_at(), 0.0}, out);
    time += options.control_period;
    states.push_back(out.state);
    return out.state;
  }
  double tip_y_at() const { return options.end_y - options.travel_direction * 0.15; }
  S run(int ticks, double force_back, double force_z) {
    S state = follower.state();
    for (int i = 0; i < ticks; ++i) state = tick(force_back, force_z);
    return state;
  }
  // From construction to the follow state: no-contact approach then a touch at the setpoint.
  void to_follow() {
    run(200, 0.0, 0.0);
    ASSERT_EQ(follower.state(), S::approach);
    // One touch at the setpoint (a few ticks when the state filter smooths the contact flag).
    for (int i = 0; i < 50 && tick(0.0, options.force_setpoint) == S::approach; ++i) {}
    ASSERT_EQ(follower.state(), S::follow);
  }
};

FollowerOptions quick_options(int direction = -1) {
  FollowerOptions o;
  o.travel_direction = direction;
  o.end_y = direction * 0.1;
  o.zeroing_duration = 0.05;
  o.state_filter_time_constant = 0.0;  // thresholds act on each reading (tested separately)
  return o;
}

// Independent reference of the laws (paper eq. 4-6 for travel direction s), written from the
// paper: Speed_y = s*V, Fy measured; uphill adds K2z*Fb to zdot and -s*Ky*Fb to ydot.
struct Reference {
  FollowerOptions o;
  void law(S state, double fy, double fz, double& vy, double& vz) const {
    const double s = o.travel_direction, fb = -s * fy;
    const double V = o.travel_speed, K1z = o.gain_normal, K2z = o.gain_uphill_lift;
    const double Th1 = o.force_setpoint;
    switch (state) {
      case S::follow: vz = K1z * (fz - Th1); vy = s * V; break;                        // (4)
      case S::uphill: vz = K1z * (fz - Th1) + K2z * fb; vy = s * V + o.gain_uphill_brake * (-s) * fb; break;  // (5)
      case S::downhill: vz = K1z * (fz - Th1); vy = o.gain_downhill_advance * fy; break;  // (6)
      case S::wall_rising: vz = V; vy = s * std::max(-o.wall_retreat_speed, K1z * (Th1 - fb)); break;
      case S::edge_falling: vz = -V; vy = -s * K1z * (Th1 + fb); break;
      default: vy = vz = 0.0;
    }
    vy = std::max(-o.max_velocity_y, std::min(o.max_velocity_y, vy));
    vz = std::max(-o.max_velocity_z, std::min(o.max_velocity_z, vz));
  }
};

TEST(Follower, ZeroingAveragesTheReadingsAtRestThenApproaches) {
  FollowerOptions o = quick_options();
  o.zeroing_duration = 0.1;
  ForceFollower follower(o);
  EXPECT_EQ(follower.state(), S::zeroing);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.03);
  double sum_y = 0.0, sum_z = 0.0;
  FollowerCommand out;
  for (int i = 0; i < 100; ++i) {
    const double fy = 0.31 + noise(rng), fz = -0.74 + noise(rng);
    sum_y += fy;
    sum_z += fz;
    const S state = follower.step({i * 1e-3, fy, fz, 0.0, 0.0}, out);
    if (i < 99) {
      EXPECT_EQ(state, S::zeroing) << i;
      EXPECT_EQ(out.velocity_y, 0.0);
      EXPECT_EQ(out.velocity_z, 0.0);
    } else {
      EXPECT_EQ(state, S::approach);  // the 100th reading completes the tare
      EXPECT_DOUBLE_EQ(out.velocity_z, -o.approach_speed);
    }
  }
  EXPECT_NEAR(follower.tare_offset_y(), sum_y / 100, 1e-12);
  EXPECT_NEAR(follower.tare_offset_z(), sum_z / 100, 1e-12);
  // The tared reading of the bias alone is ~0: no contact, still approaching.
  follower.step({0.1, 0.31, -0.74, 0.0, 0.0}, out);
  EXPECT_NEAR(out.force_y, 0.31 - sum_y / 100, 1e-12);
  EXPECT_FALSE(out.in_contact);
  EXPECT_EQ(out.state, S::approach);
}

TEST(Follower, NoZeroingStartsInApproach) {
  FollowerOptions o = quick_options();
  o.zeroing_duration = 0.0;
  ForceFollower follower(o);
  EXPECT_EQ(follower.state(), S::approach);
  EXPECT_EQ(follower.tare_offset_y(), 0.0);
}

TEST(Follower, ApproachIsSpeedLimitedAndEndsWhenTheNormalLawNoLongerSaturates) {
  Driver d(quick_options());
  d.run(60, 0.0, 0.0);
  ASSERT_EQ(d.follower.state(), S::approach);
  EXPECT_EQ(d.out.velocity_y, 0.0);
  EXPECT_DOUBLE_EQ(d.out.velocity_z, -d.options.approach_speed);
  // A light touch: in contact, but K1z (Fz - Th1) = -0.01 m/s is faster than the approach limit.
  EXPECT_EQ(d.tick(0.0, 0.5), S::approach);
  EXPECT_TRUE(d.out.in_contact);
  EXPECT_DOUBLE_EQ(d.out.velocity_z, -d.options.approach_speed);
  // Fz = Th1 - approach_speed / K1z = 1.3 N is the boundary.
  EXPECT_EQ(d.tick(0.0, 1.25), S::approach);
  EXPECT_DOUBLE_EQ(d.out.velocity_z, -d.options.approach_speed);
  EXPECT_EQ(d.tick(0.0, 1.35), S::follow);
  EXPECT_NEAR(d.out.velocity_z, d.options.gain_normal * (1.35 - 1.5), 1e-15);
  EXPECT_DOUBLE_EQ(d.out.velocity_y, -d.options.travel_speed);
}

TEST(Follower, ApproachTimeoutStops) {
  FollowerOptions o = quick_options();
  o.approach_timeout = 0.5;
  Driver d(o);
  d.run(50 + 499, 0.0, 0.0);
  EXPECT_EQ(d.follower.state(), S::approach);
  d.run(3, 0.0, 0.0);
  EXPECT_EQ(d.follower.state(), S::stopped_approach_timeout);
  EXPECT_EQ(d.follower.stop_reason(), FollowerStop::approach_timeout);
  EXPECT_EQ(d.out.velocity_z, 0.0);
  EXPECT_NE(std::string(d.follower.stop_message()).find("approach_timeout"), std::string::npos);
}

TEST(Follower, LawsMatchEquations4To6Numerically) {
  for (int variant = 0; variant < 4; ++variant) {
    const int direction = variant % 2 ? +1 : -1;
    FollowerOptions o = quick_options(direction);
    o.wall_retreat_speed = variant >= 2 ? 0.004 : 0.0;  // press only (default), bounded retreat
    o.min_state_time = 0.0;
    o.wall_rate_threshold = 0.0;  // random jumps of F_back: the force thresholds alone
    Reference ref{o};
    std::mt19937_64 rng(11 + direction);
    struct Case { S state; double fb_lo, fb_hi, fz_lo, fz_hi; };
    // Force ranges that keep each state (inside its hysteresis band).
    const Case cases[] = {
        {S::follow, -0.15, 0.25, 1.0, 2.5},
        {S::uphill, 0.35, 1.9, 0.4, 2.5},
        {S::downhill, -1.9, -0.25, 0.35, 2.5},
        {S::wall_rising, 0.55, 4.0, -0.5, 0.5},
        {S::edge_falling, -4.0, 0.0, -0.2, 0.85},
    };
    for (const Case& c : cases) {
      Driver d(o);
      d.to_follow();
      // Enter the state.
      switch (c.state) {
        case S::uphill: d.tick(0.6, 1.5); break;
        case S::downhill: d.tick(-0.6, 1.5); break;
        case S::wall_rising: d.tick(2.5, 0.0); break;
        case S::edge_falling: d.tick(0.0, 0.1); break;
        default: break;
      }
      ASSERT_EQ(d.follower.state(), c.state) << to_string(c.state);
      std::uniform_real_distribution<double> fb(c.fb_lo, c.fb_hi), fz(c.fz_lo, c.fz_hi);
      for (int i = 0; i < 500; ++i) {
        const double force_back = fb(rng), force_z = fz(rng);
        ASSERT_EQ(d.tick(force_back, force_z), c.state) << to_string(c.state) << " " << i;
        double vy = 0, vz = 0;
        ref.law(c.state, -direction * force_back, force_z, vy, vz);
        EXPECT_NEAR(d.out.velocity_y, vy, 1e-15) << to_string(c.state);
        EXPECT_NEAR(d.out.velocity_z, vz, 1e-15) << to_string(c.state);
        EXPECT_NEAR(d.out.force_back, force_back, 1e-15);
      }
    }
  }
}

TEST(Follower, ThePapersOwnFormForTravelTowardMinusY) {
  // s = -1: ydot = Speed_y + Ky Fy (eq. 5), ydot = Ky Fy (eq. 6), zdot = K1z(Fz-Th1) + K2z Fy.
  FollowerOptions o = quick_options(-1);
  o.gain_uphill_brake = o.gain_downhill_advance = 0.0035;  // one Ky, as in the paper
  o.min_state_time = 0.0;
  o.wall_rate_threshold = 0.0;
  const double Speed_y = -o.travel_speed, Ky = 0.0035, K1z = o.gain_normal, K2z = o.gain_uphill_lift;
  Driver d(o);
  d.to_follow();
  d.tick(1.2, 1.7);  // Fy = +1.2: a rising slope pushes back
  ASSERT_EQ(d.follower.state(), S::uphill);
  EXPECT_NEAR(d.out.velocity_z, K1z * (1.7 - 1.5) + K2z * 1.2, 1e-15);
  EXPECT_NEAR(d.out.velocity_y, Speed_y + Ky * 1.2, 1e-15);
  d.tick(0.0, 1.5);
  d.tick(-0.9, 1.1);  // Fy = -0.9: the surface falls away ahead
  ASSERT_EQ(d.follower.state(), S::downhill);
  EXPECT_NEAR(d.out.velocity_z, K1z * (1.1 - 1.5), 1e-15);
  EXPECT_NEAR(d.out.velocity_y, Ky * -0.9, 1e-15);
}

TEST(Follower, EachTransitionFromConstructedForces) {
  FollowerOptions o = quick_options();
  o.min_state_time = 0.0;
  o.wall_rate_threshold = 0.0;  // steps of F_back: the force thresholds alone
  const double up = o.uphill_threshold, up_exit = o.uphill_threshold - o.uphill_hysteresis;
  const double down = -o.downhill_threshold, down_exit = -(o.downhill_threshold - o.downhill_hysteresis);
  const double wall = o.wall_force_threshold, wall_exit = o.wall_force_threshold - o.wall_hysteresis;
  const double edge = o.edge_force_threshold, edge_exit = o.edge_force_threshold + o.edge_hysteresis;
  const double eps = 1e-9, fz = o.force_setpoint;
  Driver d(o);
  d.to_follow();
  // follow <-> uphill
  EXPECT_EQ(d.tick(up - eps, fz), S::follow);
  EXPECT_EQ(d.tick(up, fz), S::uphill);
  EXPECT_EQ(d.tick(up_exit, fz), S::uphill);  // inside the hysteresis band
  EXPECT_EQ(d.tick(up_exit - eps, fz), S::follow);
  // follow <-> downhill
  EXPECT_EQ(d.tick(down + eps, fz), S::follow);
  EXPECT_EQ(d.tick(down, fz), S::downhill);
  EXPECT_EQ(d.tick(down_exit, fz), S::downhill);
  EXPECT_EQ(d.tick(down_exit + eps, fz), S::follow);
  // follow -> wall_rising directly (F_back over the wall threshold), and back
  EXPECT_EQ(d.tick(wall, 0.2), S::wall_rising);
  EXPECT_EQ(d.tick(wall_exit, 0.0), S::wall_rising);
  EXPECT_EQ(d.tick(wall_exit - eps, 0.0), S::follow);
  // follow -> uphill -> wall_rising
  EXPECT_EQ(d.tick(1.0, fz), S::uphill);
  EXPECT_EQ(d.tick(wall - eps, 1.0), S::uphill);
  EXPECT_EQ(d.tick(wall, 1.0), S::wall_rising);
  EXPECT_EQ(d.tick(0.0, fz), S::follow);
  // follow -> edge_falling (Fz close to 0) and back when Fz rises again
  EXPECT_EQ(d.tick(0.0, edge + eps), S::follow);
  EXPECT_EQ(d.tick(-0.3, edge), S::edge_falling);
  EXPECT_EQ(d.tick(-1.5, edge_exit), S::edge_falling);
  EXPECT_EQ(d.tick(-1.5, edge_exit + eps), S::edge_falling);  // on the top corner: Fz < -F_back
  EXPECT_EQ(d.tick(-1.5, 1.5 - eps), S::edge_falling);
  EXPECT_EQ(d.tick(-0.5, edge_exit + eps), S::follow);  // landed on the floor below
  // downhill -> edge_falling
  EXPECT_EQ(d.tick(-1.0, fz), S::downhill);
  EXPECT_EQ(d.tick(-1.0, edge), S::edge_falling);
  EXPECT_EQ(d.tick(0.0, fz), S::follow);
  // An uphill with little Fz is not an edge: it stays uphill.
  EXPECT_EQ(d.tick(1.0, fz), S::uphill);
  EXPECT_EQ(d.tick(1.0, 0.1), S::uphill);
}

TEST(Follower, WallEnteredOnAFastRiseOfFback) {
  FollowerOptions o = quick_options();
  o.min_state_time = 0.0;
  Driver d(o);
  d.to_follow();
  // F_back ramps at 150 N/s (a stiff wall hit at travel speed) from 0.
  S state = S::follow;
  double force_back = 0.0;
  for (int i = 0; i < 100 && state != S::wall_rising; ++i) {
    force_back += 150.0 * o.control_period;
    state = d.tick(force_back, 1.5);
  }
  EXPECT_EQ(state, S::wall_rising);
  EXPECT_LT(force_back, o.wall_force_threshold);  // the rate fired before the force threshold
  EXPECT_GE(d.out.force_back_rate, o.wall_rate_threshold);
  // A slow ramp (2 N/s, a gentle slope) does not enter the wall state below the force threshold.
  Driver slow(o);
  slow.to_follow();
  force_back = 0.0;
  for (int i = 0; i < 900; ++i) {
    force_back += 2.0 * o.control_period;
    state = slow.tick(force_back, 1.5);
    if (force_back < o.wall_force_threshold) ASSERT_NE(state, S::wall_rising) << force_back;
  }
  EXPECT_EQ(state, S::uphill);
}

TEST(Follower, MinimumDwellDelaysTheNextChange) {
  FollowerOptions o = quick_options();
  o.min_state_time = 0.01;
  Driver d(o);
  d.to_follow();
  int ticks = 0;
  while (d.tick(1.0, 1.5) == S::follow) ++ticks;
  EXPECT_GE(ticks, 8);  // dwell in follow after entering it from approach
  EXPECT_LE(ticks, 11);
  ticks = 0;
  while (d.tick(0.0, 1.5) == S::uphill) ++ticks;
  EXPECT_GE(ticks, 9);
  EXPECT_LE(ticks, 11);
}

int count_changes(const std::vector<S>& states) {
  int changes = 0;
  for (std::size_t i = 1; i < states.size(); ++i) changes += states[i] != states[i - 1];
  return changes;
}

TEST(Follower, HysteresisPreventsChatterUnderNoiseNearAThreshold) {
  // F_back noisy around the uphill threshold, Fz noisy around the setpoint, seeded.
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    FollowerOptions with = quick_options();
    with.min_state_time = 0.0;  // hysteresis alone
    FollowerOptions without = with;
    without.uphill_hysteresis = 0.0;
    for (int variant = 0; variant < 2; ++variant) {
      Driver d(variant == 0 ? with : without);
      d.to_follow();
      std::mt19937_64 rng(seed);
      std::normal_distribution<double> noise(0.0, 0.03);
      const std::size_t start = d.states.size();
      for (int i = 0; i < 5000; ++i) {
        const double force_back = std::max(-0.09, std::min(0.09, noise(rng)));
        d.tick(with.uphill_threshold - 0.05 + force_back, 1.5 + noise(rng));
      }
      const std::vector<S> tail(d.states.begin() + static_cast<long>(start), d.states.end());
      const int changes = count_changes(tail);
      if (variant == 0) {
        EXPECT_LE(changes, 1) << "seed " << seed;  // enters uphill once, never leaves
      } else {
        EXPECT_GT(changes, 100) << "seed " << seed;  // the same noise without hysteresis chatters
      }
    }
  }
}

TEST(Follower, StateFilterDelaysDecisionsByItsTimeConstantOnly) {
  FollowerOptions o = quick_options();
  o.min_state_time = 0.0;
  o.wall_rate_threshold = 0.0;
  o.state_filter_time_constant = 0.01;
  Driver d(o);
  d.to_follow();
  d.run(50, 0.0, 1.5);
  // Step of F_back 0 -> 1 N: the smoothed value crosses uphill_threshold (0.5 N) after n ticks,
  // with 1 - (tau/(tau+dt))^n >= 0.5 (reference written here).
  const double keep = o.state_filter_time_constant / (o.state_filter_time_constant + o.control_period);
  int expected = 0;
  for (double smoothed = 0.0; smoothed < o.uphill_threshold; ++expected) {
    smoothed = 1.0 - std::pow(keep, expected + 1);
  }
  int ticks = 0;
  while (d.tick(1.0, 1.5) == S::follow) ++ticks;
  EXPECT_EQ(ticks + 1, expected);
  EXPECT_EQ(d.follower.state(), S::uphill);
  // The laws use the reading, not the smoothed value: eq. 5 with F_back = 1 N exactly.
  EXPECT_NEAR(d.out.velocity_y, -(o.travel_speed - o.gain_uphill_brake * 1.0), 1e-15);
  EXPECT_LT(d.out.force_back_smoothed, 1.0);
}

TEST(Follower, ImpactsAreDecidedOnTheReadingsDespiteTheStateFilter) {
  FollowerOptions o = quick_options();
  o.min_state_time = 0.0;
  o.wall_rate_threshold = 0.0;
  o.state_filter_time_constant = 0.05;  // a long filter: the smoothed F_back would take ~50 ticks
  Driver d(o);
  d.to_follow();
  d.run(100, 0.0, 1.5);
  EXPECT_EQ(d.tick(o.wall_force_threshold, 1.5), S::wall_rising);  // the wall, at once
  EXPECT_LT(d.out.force_back_smoothed, o.uphill_threshold);
  d.run(400, 0.0, 1.5);  // over the wall top onto the floor above: follow
  d.run(400, 0.0, 0.0);  // off that floor's edge: smoothed Fz decays, then the edge
  ASSERT_EQ(d.follower.state(), S::edge_falling);
  EXPECT_EQ(d.tick(-0.5, 1.0), S::follow);  // landing on the floor below, at once
  EXPECT_LT(d.out.force_z_smoothed, o.edge_force_threshold);
}

TEST(Follower, StateFilterRemovesChatterUnderHeavyNoise) {
  // 0.1 N white noise (five times the default test noise) around the uphill threshold.
  int changes[2] = {0, 0};
  for (int filtered = 0; filtered < 2; ++filtered) {
    FollowerOptions o = quick_options();
    o.min_state_time = 0.0;
    o.wall_rate_threshold = 0.0;  // the uphill band alone (0.1 N white noise is ~5 sigma of rate)
    o.state_filter_time_constant = filtered ? 0.01 : 0.0;
    Driver d(o);
    d.to_follow();
    std::mt19937_64 rng(77);
    std::normal_distribution<double> noise(0.0, 0.1);
    const std::size_t start = d.states.size();
    for (int i = 0; i < 5000; ++i) d.tick(o.uphill_threshold - 0.05 + noise(rng), 1.5 + noise(rng));
    changes[filtered] =
        count_changes(std::vector<S>(d.states.begin() + static_cast<long>(start), d.states.end()));
  }
  EXPECT_GT(changes[0], 50);
  EXPECT_LE(changes[1], 1);
}

TEST(Follower, DwellAloneLimitsTheRateOfChanges) {
  FollowerOptions o = quick_options();
  o.uphill_hysteresis = 0.0;
  o.min_state_time = 0.05;
  Driver d(o);
  d.to_follow();
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.05);
  const std::size_t start = d.states.size();
  for (int i = 0; i < 5000; ++i) d.tick(o.uphill_threshold + noise(rng), 1.5);
  const std::vector<S> tail(d.states.begin() + static_cast<long>(start), d.states.end());
  EXPECT_LE(count_changes(tail), 5000 / 50 + 1);
}

TEST(Follower, ForceLimitStopsAndStaysStopped) {
  Driver d(quick_options());
  d.to_follow();
  d.run(20, 0.0, 1.5);
  EXPECT_FALSE(is_terminal(d.tick(6.0, 7.9)));  // |F| = 9.92 N <= 10 N
  EXPECT_EQ(d.tick(6.0, 8.1), S::stopped_force_limit);  // 10.06 N
  EXPECT_EQ(d.out.velocity_y, 0.0);
  EXPECT_EQ(d.out.velocity_z, 0.0);
  EXPECT_EQ(d.follower.stop_reason(), FollowerStop::force_limit);
  EXPECT_NE(std::string(d.follower.stop_message()).find("force_limit"), std::string::npos);
  EXPECT_EQ(d.run(50, 0.0, 1.5), S::stopped_force_limit);
  EXPECT_EQ(d.out.velocity_y, 0.0);
  d.follower.reset();
  EXPECT_EQ(d.follower.state(), S::zeroing);
  EXPECT_EQ(d.follower.stop_reason(), FollowerStop::none);
}

TEST(Follower, ForceLimitAlsoDuringApproachAndZeroing) {
  Driver a(quick_options());
  EXPECT_EQ(a.tick(0.0, 12.0), S::stopped_force_limit);
  Driver b(quick_options());
  b.run(60, 0.0, 0.0);
  EXPECT_EQ(b.tick(-11.0, 0.0), S::stopped_force_limit);
}

TEST(Follower, ContactLostLongerThanTheTimeoutStops) {
  FollowerOptions o = quick_options();
  o.contact_lost_timeout = 0.2;
  o.edge_descent_timeout = 0.2;
  Driver d(o);
  d.to_follow();
  // A short loss (0.15 s, through edge_falling) is tolerated.
  d.run(150, 0.0, 0.0);
  EXPECT_EQ(d.follower.state(), S::edge_falling);
  EXPECT_EQ(d.run(50, 0.0, 1.5), S::follow);
  // Within the contact hysteresis band (0.1 <= |F| < 0.2) the flag keeps its last value.
  d.tick(0.0, 0.15);
  EXPECT_TRUE(d.out.in_contact);
  d.tick(0.0, 0.05);
  EXPECT_FALSE(d.out.in_contact);
  d.tick(0.0, 0.15);
  EXPECT_FALSE(d.out.in_contact);
  // A long loss stops, after the timeout and not before, across state changes.
  int ticks = 2;
  while (d.tick(0.0, 0.0) != S::stopped_contact_lost) ++ticks;
  EXPECT_NEAR(ticks * o.control_period, o.contact_lost_timeout, 2.5e-3);
  EXPECT_EQ(d.follower.stop_reason(), FollowerStop::contact_lost);
  EXPECT_EQ(d.out.velocity_z, 0.0);
}

TEST(Follower, TheFreeDescentPastAnEdgeHasItsOwnTimeout) {
  FollowerOptions o = quick_options();
  o.contact_lost_timeout = 0.2;
  o.edge_descent_timeout = 0.6;
  Driver d(o);
  d.to_follow();
  int ticks = 0;
  while (d.tick(0.0, 0.0) != S::stopped_contact_lost) ++ticks;  // Fz ~ 0: edge_falling, descending
  EXPECT_NEAR(ticks * o.control_period, o.edge_descent_timeout, 2.5e-3);
  EXPECT_NE(std::string(d.follower.stop_message()).find("edge_descent_timeout"), std::string::npos);
}

TEST(Follower, ForceLostOverAWallTopIsACrestNotAFallingEdge) {
  // Climbing a wall the face carries the tool: when every force vanishes (the tool cleared the
  // top corner, or a free joint let it spring off the face) the floor above is ahead and below.
  // The default law descends along the travel to it; edge_falling would press back, away.
  for (int direction : {-1, +1}) {
    FollowerOptions o = quick_options(direction);
    o.min_state_time = 0.0;
    o.wall_rate_threshold = 0.0;
    Driver d(o);
    d.to_follow();
    d.run(20, 0.0, o.force_setpoint);
    ASSERT_EQ(d.tick(o.wall_force_threshold, 0.3), S::wall_rising);
    d.run(200, 1.6, -0.2);  // pressing on the face, sliding up (friction pulls down)
    ASSERT_EQ(d.follower.state(), S::wall_rising);
    for (int i = 0; i < 300; ++i) {  // 0.3 s off the top: no force at all
      ASSERT_EQ(d.tick(0.0, 0.0), S::follow) << i;
      EXPECT_DOUBLE_EQ(d.out.velocity_y, direction * o.travel_speed);  // along the travel
      EXPECT_LT(d.out.velocity_z, 0.0);                                 // and down
    }
    // Landed on the floor above: from there an edge is an edge again.
    d.run(20, 0.0, o.edge_force_threshold + o.edge_hysteresis + 0.05);
    ASSERT_EQ(d.follower.state(), S::follow);
    EXPECT_EQ(d.tick(-0.2, 0.1), S::edge_falling);
    EXPECT_GT(d.out.velocity_y * -direction, 0.0);  // presses back toward the face behind
  }
}

TEST(Follower, TheFreeDescentPastAnEdgeIsBoundedByItsDepth) {
  // A free descent out of contact past an edge: crossing a large backlash gap after the reversal
  // toward the face takes seconds without descending; the descent's depth, not its time, ends it.
  FollowerOptions o = quick_options();
  o.edge_descent_depth = 0.02;
  o.edge_descent_timeout = 100.0;
  ForceFollower follower(o);
  FollowerCommand out;
  double t = 0.0, z = 0.01;
  const double s = o.travel_direction, y = o.end_y - s * 0.15;
  for (int i = 0; i < 60; ++i, t += 1e-3) follower.step({t, 0.0, 0.0, y, z}, out);
  follower.step({t += 1e-3, 0.0, o.force_setpoint, y, z}, out);
  ASSERT_EQ(out.state, S::follow);
  for (int i = 0; i < 5000; ++i) {  // 5 s standing still out of contact (a gap crossed): no stop
    follower.step({t += 1e-3, 0.0, 0.0, y, z}, out);
    if (i >= 20) ASSERT_EQ(out.state, S::edge_falling) << i;  // after the dwell in follow
  }
  // Then descending at 10 mm/s: stops once 20 mm below where contact was lost, not before.
  const double lost_z = z;
  while (true) {
    z -= 1e-5;
    follower.step({t += 1e-3, 0.0, 0.0, y, z}, out);
    if (out.state != S::edge_falling) break;
    ASSERT_LE(lost_z - z, o.edge_descent_depth + 1e-12);
  }
  EXPECT_EQ(out.state, S::stopped_contact_lost);
  EXPECT_NEAR(lost_z - z, o.edge_descent_depth, 2e-5);
  EXPECT_NE(std::string(follower.stop_message()).find("edge_descent_depth"), std::string::npos);
  EXPECT_EQ(out.velocity_z, 0.0);
  // Contact found again on the way down restarts the depth from the next loss.
  ForceFollower again(o);
  t = 0.0;
  z = 0.01;
  for (int i = 0; i < 60; ++i, t += 1e-3) again.step({t, 0.0, 0.0, y, z}, out);
  again.step({t += 1e-3, 0.0, o.force_setpoint, y, z}, out);
  for (int i = 0; i < 1500; ++i) {  // 15 mm, touch the face, 15 mm more: 30 mm in all
    z -= 1e-5;
    again.step({t += 1e-3, 0.0, 0.0, y, z}, out);
  }
  again.step({t += 1e-3, -s * -0.5, 0.5, y, z}, out);  // the face behind (F_back < 0), Fz low
  ASSERT_EQ(out.state, S::edge_falling);
  for (int i = 0; i < 1500; ++i) {
    z -= 1e-5;
    again.step({t += 1e-3, 0.0, 0.0, y, z}, out);
  }
  EXPECT_EQ(out.state, S::edge_falling);
}

TEST(Follower, EndOfTravelIsDoneInBothDirections) {
  for (int direction : {-1, +1}) {
    FollowerOptions o = quick_options(direction);
    ForceFollower follower(o);
    FollowerCommand out;
    double t = 0.0;
    for (int i = 0; i < 60; ++i, t += 1e-3) follower.step({t, 0.0, 0.0, 0.0, 0.01}, out);
    follower.step({t, 0.0, 1.5, 0.0, 0.0}, out);
    ASSERT_EQ(out.state, S::follow);
    // Before end_y: following; at end_y (s*(tool_centre_y-end_y) >= 0): done, zero velocity.
    EXPECT_EQ(follower.step({t += 1e-3, 0.0, 1.5, o.end_y - direction * 1e-6, 0.0}, out), S::follow);
    EXPECT_EQ(follower.step({t += 1e-3, 0.0, 1.5, o.end_y, 0.0}, out), S::done);
    EXPECT_EQ(out.velocity_y, 0.0);
    EXPECT_EQ(follower.stop_reason(), FollowerStop::end_of_travel);
    EXPECT_EQ(follower.step({t += 1e-3, 0.0, 1.5, 0.0, 0.0}, out), S::done);  // stays done
  }
}

TEST(Follower, NonFiniteInputStops) {
  Driver d(quick_options());
  d.to_follow();
  FollowerCommand out;
  d.follower.step({d.time, std::nan(""), 1.5, 0.0, 0.0}, out);
  EXPECT_EQ(out.state, S::stopped_invalid_input);
  EXPECT_EQ(out.velocity_y, 0.0);
  EXPECT_EQ(d.follower.stop_reason(), FollowerStop::invalid_input);
}

TEST(Follower, TravelTowardPlusYMirrorsMinusY) {
  // The same seeded script of (F_back, Fz) gives the same states, mirrored ydot, equal zdot.
  Driver minus(quick_options(-1)), plus(quick_options(+1));
  minus.to_follow();
  plus.to_follow();
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> fb(-2.5, 3.0), fz(-0.2, 3.0);
  std::uniform_int_distribution<int> hold(1, 40);
  int distinct = 0;
  std::vector<bool> seen(16, false);
  for (int block = 0; block < 400; ++block) {
    const double force_back = fb(rng), force_z = fz(rng);
    for (int i = hold(rng); i > 0; --i) {
      const S a = minus.tick(force_back, force_z), b = plus.tick(force_back, force_z);
      ASSERT_EQ(a, b);
      ASSERT_DOUBLE_EQ(minus.out.velocity_y, -plus.out.velocity_y);
      ASSERT_DOUBLE_EQ(minus.out.velocity_z, plus.out.velocity_z);
      ASSERT_DOUBLE_EQ(minus.out.force_y, -plus.out.force_y);
      if (!seen[static_cast<int>(a)]) {
        seen[static_cast<int>(a)] = true;
        ++distinct;
      }
    }
    if (is_terminal(minus.follower.state())) break;
  }
  EXPECT_GE(distinct, 5) << minus.follower.stop_message();  // the script visited most states
}

// The transition graph of the state machine: which state may follow which.
bool allowed(S from, S to) {
  if (from == to) return true;
  if (is_terminal(from)) return false;  // absorbing until reset()
  if (to == S::done || to == S::stopped_force_limit || to == S::stopped_invalid_input) return true;
  switch (from) {
    case S::zeroing: return to == S::approach;
    case S::approach: return to == S::follow || to == S::stopped_approach_timeout;
    case S::follow:
      return to == S::uphill || to == S::downhill || to == S::wall_rising ||
             to == S::edge_falling || to == S::stopped_contact_lost;
    case S::uphill: return to == S::follow || to == S::wall_rising || to == S::stopped_contact_lost;
    case S::downhill: return to == S::follow || to == S::edge_falling || to == S::stopped_contact_lost;
    case S::wall_rising:
    case S::edge_falling: return to == S::follow || to == S::stopped_contact_lost;
    default: return false;
  }
}

TEST(Follower, InvariantsOverSeededRandomRuns) {
  // Random valid options, random piecewise-constant noisy forces, random tip motion: only graph
  // edges are taken, every command is within the speed limits, terminal states command zero,
  // a contact-lost stop comes only after contact_lost_timeout without contact.
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int terminal_runs = 0;
  for (int run = 0; run < 300; ++run) {
    FollowerOptions o;
    o.travel_direction = unit(rng) < 0.5 ? -1 : 1;
    o.end_y = o.travel_direction * 0.1;
    o.force_setpoint = 1.0 + unit(rng);
    o.min_state_time = 0.02 * unit(rng);
    o.uphill_hysteresis = 0.4 * o.uphill_threshold * unit(rng);
    o.max_velocity_y = 0.01 + 0.02 * unit(rng);
    o.contact_lost_timeout = 0.05 + 0.3 * unit(rng);
    o.approach_timeout = 0.5 + unit(rng);
    ForceFollower follower(o);
    FollowerCommand out;
    S previous = follower.state();
    double tool_centre_y = -o.end_y, time = 0.0, lost_for = 0.0;
    std::uniform_real_distribution<double> fb(-3.0, 4.0), fz(-0.5, 4.0);
    std::normal_distribution<double> noise(0.0, 0.05);
    std::uniform_int_distribution<int> hold(1, 200);
    for (int block = 0; block < 60; ++block) {
      const double force_back = fb(rng), force_z = fz(rng);
      const bool nan = unit(rng) < 0.002;
      for (int i = hold(rng); i > 0; --i) {
        const double s = o.travel_direction;
        FollowerInput in{time, -s * (force_back + noise(rng)), force_z + noise(rng), tool_centre_y, 0.0};
        if (nan && i == 1) in.force_z = NAN;
        const S state = follower.step(in, out);
        ASSERT_TRUE(allowed(previous, state)) << to_string(previous) << " -> " << to_string(state);
        ASSERT_LE(std::abs(out.velocity_y), o.max_velocity_y);
        ASSERT_LE(std::abs(out.velocity_z), o.max_velocity_z);
        if (is_terminal(state)) {
          ASSERT_EQ(out.velocity_y, 0.0);
          ASSERT_EQ(out.velocity_z, 0.0);
        }
        if (state == S::stopped_contact_lost && previous != state) {
          ASSERT_GE(lost_for + 1.5 * o.control_period, o.contact_lost_timeout);
        }
        lost_for = out.in_contact || !is_following(state) ? 0.0 : lost_for + o.control_period;
        previous = state;
        tool_centre_y += out.velocity_y * o.control_period;
        time += o.control_period;
      }
    }
    terminal_runs += is_terminal(previous);
  }
  EXPECT_GT(terminal_runs, 100);  // the sweep reached the stops too
}

TEST(Follower, StepDoesNotAllocate) {
  Driver d(quick_options());
  d.states.reserve(20000);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> fb(-2.0, 2.5), fz(0.0, 2.5);
  const long long before = g_allocations.load();
  for (int i = 0; i < 10000; ++i) d.tick(fb(rng), fz(rng));
  EXPECT_EQ(g_allocations.load(), before);
}

TEST(Follower, StateNames) {
  EXPECT_STREQ(to_string(S::wall_rising), "wall_rising");
  EXPECT_STREQ(to_string(S::stopped_contact_lost), "stopped_contact_lost");
  EXPECT_TRUE(is_terminal(S::done));
  EXPECT_FALSE(is_terminal(S::edge_falling));
  EXPECT_TRUE(is_following(S::edge_falling));
  EXPECT_FALSE(is_following(S::approach));
}

TEST(Follower, BadOptionsNameTheField) {
  struct Bad { const char* field; std::function<void(FollowerOptions&)> set; };
  const std::vector<Bad> cases = {
      {"control_period", [](FollowerOptions& o) { o.control_period = 0.0; }},
      {"travel_direction", [](FollowerOptions& o) { o.travel_direction = 0; }},
      {"travel_direction", [](FollowerOptions& o) { o.travel_direction = 2; }},
      {"end_y", [](FollowerOptions& o) { o.end_y = std::nan(""); }},
      {"force_setpoint", [](FollowerOptions& o) { o.force_setpoint = -1.0; }},
      {"travel_speed", [](FollowerOptions& o) { o.travel_speed = 0.0; }},
      {"travel_speed", [](FollowerOptions& o) { o.travel_speed = 0.05; }},  // > max_velocity_y
      {"gain_normal", [](FollowerOptions& o) { o.gain_normal = 0.0; }},
      {"gain_uphill_lift", [](FollowerOptions& o) { o.gain_uphill_lift = -0.1; }},
      {"gain_uphill_brake", [](FollowerOptions& o) { o.gain_uphill_brake = INFINITY; }},
      {"gain_downhill_advance", [](FollowerOptions& o) { o.gain_downhill_advance = 0.0; }},
      // The paper's single Ky at these magnitudes (0.0087): V / Ky = 0.86 N < the wall threshold.
      {"gain_uphill_brake", [](FollowerOptions& o) { o.gain_uphill_brake = 0.0087; }},
      {"uphill_threshold", [](FollowerOptions& o) { o.uphill_threshold = 0.0; }},
      {"uphill_hysteresis", [](FollowerOptions& o) { o.uphill_hysteresis = 0.5; }},
      {"downhill_threshold", [](FollowerOptions& o) { o.downhill_threshold = -0.4; }},
      {"downhill_hysteresis", [](FollowerOptions& o) { o.downhill_hysteresis = -0.1; }},
      {"wall_force_threshold", [](FollowerOptions& o) { o.wall_force_threshold = 0.4; }},
      {"wall_rate_threshold", [](FollowerOptions& o) { o.wall_rate_threshold = -1.0; }},
      {"wall_hysteresis", [](FollowerOptions& o) { o.wall_hysteresis = 2.0; }},
      {"wall_retreat_speed", [](FollowerOptions& o) { o.wall_retreat_speed = -0.001; }},
      {"wall_retreat_speed", [](FollowerOptions& o) { o.wall_retreat_speed = 0.03; }},
      {"edge_force_threshold", [](FollowerOptions& o) { o.edge_force_threshold = 1.5; }},
      {"edge_hysteresis", [](FollowerOptions& o) { o.edge_hysteresis = 1.3; }},
      {"rate_filter_time_constant", [](FollowerOptions& o) { o.rate_filter_time_constant = -1.0; }},
      {"state_filter_time_constant", [](FollowerOptions& o) { o.state_filter_time_constant = NAN; }},
      {"min_state_time", [](FollowerOptions& o) { o.min_state_time = -0.01; }},
      {"max_velocity_y", [](FollowerOptions& o) { o.max_velocity_y = 0.0; }},
      {"max_velocity_z", [](FollowerOptions& o) { o.max_velocity_z = -1.0; }},
      {"approach_speed", [](FollowerOptions& o) { o.approach_speed = 0.0; }},
      {"approach_speed", [](FollowerOptions& o) { o.approach_speed = 0.03; }},
      {"approach_timeout", [](FollowerOptions& o) { o.approach_timeout = 0.0; }},
      {"contact_threshold", [](FollowerOptions& o) { o.contact_threshold = 0.0; }},
      {"contact_threshold", [](FollowerOptions& o) { o.contact_threshold = 2.0; }},
      {"contact_hysteresis", [](FollowerOptions& o) { o.contact_hysteresis = 0.2; }},
      {"contact_lost_timeout", [](FollowerOptions& o) { o.contact_lost_timeout = 0.0; }},
      {"edge_descent_timeout", [](FollowerOptions& o) { o.edge_descent_timeout = 0.0; }},
      {"edge_descent_depth", [](FollowerOptions& o) { o.edge_descent_depth = 0.0; }},
      {"edge_descent_depth", [](FollowerOptions& o) { o.edge_descent_depth = std::nan(""); }},
      {"zeroing_duration", [](FollowerOptions& o) { o.zeroing_duration = -1.0; }},
      {"force_limit", [](FollowerOptions& o) { o.force_limit = 1.0; }},
      {"force_limit", [](FollowerOptions& o) { o.force_limit = 1.9; }},  // < wall threshold
  };
  EXPECT_NO_THROW(ForceFollower{FollowerOptions{}});
  for (const Bad& bad : cases) {
    FollowerOptions o;
    bad.set(o);
    try {
      ForceFollower follower(o);
      ADD_FAILURE() << bad.field << " accepted";
    } catch (const InvalidArgument& error) {
      const std::string message = error.what();
      EXPECT_EQ(message.rfind(bad.field, 0), 0u) << message;  // the message starts with the field
      EXPECT_NE(message.find("must be"), std::string::npos) << message;
    }
  }
}

}  // namespace
}  // namespace psdtrace
