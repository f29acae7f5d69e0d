// ForceFollower in a closed loop with a toy plant written here (independent of the sim area):
// an ideal point robot carrying a disc tip of radius r moves at the commanded velocity; the
// surface is a polyline with penalty contact (stiffness, damping) and Coulomb friction; the
// force sensor adds a bias and seeded noise. Each contour must be followed to the end of travel
// with contact kept, on a soft and a stiff contact, in both travel directions.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "psdtrace/follower.hpp"

namespace psdtrace {
namespace {

struct Point { double y, z; };
}  // namespace
inline void PrintTo(FollowerState state, std::ostream* os) { *os << to_string(state); }
namespace {

// Highest surface point of the polyline above y (interpolated on the segments spanning y).
double surface_height(const std::vector<Point>& contour, double y) {
  double height = -INFINITY;
  for (std::size_t i = 0; i + 1 < contour.size(); ++i) {
    const Point a = contour[i], b = contour[i + 1];
    if ((y - a.y) * (y - b.y) > 0.0) continue;
    const double t = a.y == b.y ? 1.0 : (y - a.y) / (b.y - a.y);
    height = std::max(height, a.z + t * (b.z - a.z));
  }
  return height;
}

struct ToyPlant {
  std::vector<Point> contour;  // polyline, material below
  double radius = 0.003;       // tip disc [m]
  double stiffness = 2.0e3;    // [N/m]
  double damping = 2.0;        // [N s/m]
  double friction = 0.15;      // Coulomb coefficient
  Point tip{0.0, 0.0};         // disc centre [m]

  // Force of the surface on the tool for the tip moving at (vy, vz). The polyline is split
  // into faces at the vertices where it turns by more than 15 deg (a finely sampled smooth
  // curve is one face, each side of a corner is another). Each face in contact gives one
  // contact, its deepest segment-interior point; a convex vertex gives one when the disc
  // centre lies in its wedge. Contacts of different faces add up (both sides of a concave
  // corner push), so a new face's force starts from zero penetration: no jump.
  void force(double vy, double vz, double& fy, double& fz, double& penetration_max) const {
    struct Contact { double delta, ny, nz; long face; };
    std::vector<Contact> accepted;
    fy = fz = 0.0;
    penetration_max = 0.0;
    const std::size_t n = contour.size();
    std::vector<double> t(n - 1);
    std::vector<long> face(n - 1, 0);
    for (std::size_t i = 0; i + 1 < n; ++i) {
      const Point a = contour[i], b = contour[i + 1];
      const double dy = b.y - a.y, dz = b.z - a.z;
      t[i] = ((tip.y - a.y) * dy + (tip.z - a.z) * dz) / (dy * dy + dz * dz);
      if (i > 0) {
        const Point p = contour[i - 1];
        const double turn = std::abs(std::remainder(
            std::atan2(dz, dy) - std::atan2(a.z - p.z, a.y - p.y), 2 * M_PI));
        face[i] = face[i - 1] + (turn > M_PI / 12 ? 1 : 0);
      }
    }
    auto candidate = [&](double cy, double cz, long id) {
      const double ny = tip.y - cy, nz = tip.z - cz, d = std::hypot(ny, nz);
      if (!(d > 0.0 && d < radius)) return;
      for (Contact& c : accepted) {
        if (c.face == id) {
          if (radius - d > c.delta) c = {radius - d, ny / d, nz / d, id};
          return;
        }
      }
      accepted.push_back({radius - d, ny / d, nz / d, id});
    };
    for (std::size_t i = 0; i + 1 < n; ++i) {
      if (t[i] > 0.0 && t[i] < 1.0) {
        const Point a = contour[i], b = contour[i + 1];
        candidate(a.y + t[i] * (b.y - a.y), a.z + t[i] * (b.z - a.z), face[i]);
      }
    }
    for (std::size_t k = 1; k + 1 < n; ++k) {
      if (t[k - 1] >= 1.0 && t[k] <= 0.0) candidate(contour[k].y, contour[k].z, -1 - static_cast<long>(k));
    }
    for (const Contact& c : accepted) {
      const double normal_velocity = vy * c.ny + vz * c.nz;
      const double normal = std::max(0.0, stiffness * c.delta - damping * normal_velocity);
      const double ty = vy - normal_velocity * c.ny, tz = vz - normal_velocity * c.nz;
      const double speed = std::sqrt(ty * ty + tz * tz + 1e-8);  // regularised at 0.1 mm/s
      fy += normal * c.ny - friction * normal * ty / speed;
      fz += normal * c.nz - friction * normal * tz / speed;
      penetration_max = std::max(penetration_max, c.delta);
    }
  }
};

// Contours for travel toward -y (from y = +0.1 to -0.1); mirrored for +y.
std::vector<Point> flat() { return {{0.2, 0.0}, {-0.2, 0.0}}; }
std::vector<Point> slope30() {
  const double rise = 0.04 * std::tan(M_PI / 6);  // 30 deg up over 40 mm, flat top, 30 deg down
  return {{0.2, 0.0}, {0.06, 0.0}, {0.02, rise}, {-0.02, rise}, {-0.06, 0.0}, {-0.2, 0.0}};
}
std::vector<Point> sinusoid() {  // 10 mm amplitude, 80 mm period: slopes up to 38 deg
  std::vector<Point> points;
  for (int i = 0; i <= 800; ++i) {
    const double y = 0.2 - 0.4 * i / 800.0;
    points.push_back({y, 0.01 * std::sin(2 * M_PI * y / 0.08)});
  }
  return points;
}
std::vector<Point> step90() {  // 20 mm wall up at y = 0.03, plateau, 20 mm wall down at -0.03
  return {{0.2, 0.0}, {0.03, 0.0}, {0.03, 0.02}, {-0.03, 0.02}, {-0.03, 0.0}, {-0.2, 0.0}};
}

struct LoopResult {
  FollowerState final_state = FollowerState::zeroing;
  double duration = 0.0;
  double contact_fraction = 0.0;   // following ticks with a true contact / following ticks
  double force_rms_error = 0.0;    // RMS of (|F_true| - setpoint) over following ticks
  double force_max = 0.0;
  int entries[16] = {0};           // times each state was entered
  int changes = 0;                 // state changes while following
  double final_tip_z = 0.0;
  std::string message;
};

// sensor_lag: first-order low-pass of the force sensor [s]; drive_lag: first-order lag of the
// robot's velocity behind the command [s] (0, 0 = the ideal robot and sensor).
LoopResult run_loop(std::vector<Point> contour, int direction, double stiffness,
                    std::uint64_t seed, const std::string& trace_path = "",
                    double sensor_lag = 0.0, double drive_lag = 0.0,
                    const FollowerOptions& base = FollowerOptions{}, double noise_sigma = 0.02) {
  std::FILE* trace = trace_path.empty() ? nullptr : std::fopen(trace_path.c_str(), "w");
  if (trace) std::fprintf(trace, "time,tool_centre_y,tool_centre_z,force_y,force_z,force_back,rate,state,velocity_y,velocity_z\n");
  FollowerOptions options = base;
  options.travel_direction = direction;
  options.end_y = direction * 0.1;
  if (direction > 0) {
    for (Point& p : contour) p.y = -p.y;
    std::reverse(contour.begin(), contour.end());
  }
  ToyPlant plant;
  plant.contour = contour;
  plant.stiffness = stiffness;
  const double start_y = -direction * 0.1;  // 5 mm above the surface at the start
  plant.tip = {start_y, surface_height(contour, start_y) + plant.radius + 0.005};
  ForceFollower follower(options);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_sigma);  // sensor noise [N]
  const double bias_y = 0.12, bias_z = -0.25;          // sensor bias, removed by the tare
  const double dt = options.control_period;
  FollowerCommand command;
  LoopResult result;
  long following = 0, in_contact = 0;
  double error_sq = 0.0;
  FollowerState previous = follower.state();
  double vy = 0.0, vz = 0.0, sensed_y = 0.0, sensed_z = 0.0;
  for (long tick = 0; tick < 200000; ++tick) {
    double fy, fz, penetration;
    plant.force(vy, vz, fy, fz, penetration);
    const double sensor_alpha = dt / (sensor_lag + dt);
    sensed_y += sensor_alpha * (fy - sensed_y);
    sensed_z += sensor_alpha * (fz - sensed_z);
    const FollowerInput input{tick * dt, sensed_y + bias_y + noise(rng),
                              sensed_z + bias_z + noise(rng), plant.tip.y, plant.tip.z};
    const FollowerState state = follower.step(input, command);
    if (trace && tick % 10 == 0) {
      std::fprintf(trace, "%.4f,%.7f,%.7f,%.5f,%.5f,%.5f,%.3f,%d,%.6f,%.6f\n", input.time,
                   plant.tip.y, plant.tip.z, fy, fz, command.force_back, command.force_back_rate,
                   static_cast<int>(state), command.velocity_y, command.velocity_z);
    }
    if (state != previous) {
      ++result.entries[static_cast<int>(state)];
      result.changes += is_following(previous) && is_following(state);
    }
    previous = state;
    if (is_following(state)) {
      ++following;
      in_contact += penetration > 0.0;
      const double magnitude = std::hypot(fy, fz);
      error_sq += (magnitude - options.force_setpoint) * (magnitude - options.force_setpoint);
      result.force_max = std::max(result.force_max, magnitude);
    }
    if (is_terminal(state)) {
      result.duration = tick * dt;
      break;
    }
    const double drive_alpha = dt / (drive_lag + dt);
    vy += drive_alpha * (command.velocity_y - vy);
    vz += drive_alpha * (command.velocity_z - vz);
    plant.tip.y += vy * dt;  // ideal robot: moves at the commanded velocity
    plant.tip.z += vz * dt;
  }
  if (trace) std::fclose(trace);
  result.final_state = follower.state();
  result.contact_fraction = following ? static_cast<double>(in_contact) / following : 0.0;
  result.force_rms_error = following ? std::sqrt(error_sq / following) : 0.0;
  result.final_tip_z = plant.tip.z;
  result.message = follower.stop_message();
  return result;
}

struct Scenario {
  const char* name;
  std::vector<Point> (*contour)();
  double final_surface_z;
};

class ClosedLoop : public ::testing::TestWithParam<std::tuple<int, double, int>> {};

TEST_P(ClosedLoop, FollowsToTheEndWithContactKept) {
  const auto [scenario_index, stiffness, direction] = GetParam();
  const Scenario scenarios[] = {{"flat", flat, 0.0},
                                {"slope30", slope30, 0.0},
                                {"step90", step90, 0.0},
                                {"sinusoid", sinusoid, 0.01 * std::sin(2 * M_PI * -0.1 / 0.08)}};
  const Scenario& scenario = scenarios[scenario_index];
  // PSDTRACE_TRACE_DIR=dir writes one CSV trace per run (for plots; off in CI).
  const char* trace_dir = std::getenv("PSDTRACE_TRACE_DIR");
  const std::string trace = trace_dir ? std::string(trace_dir) + "/" + scenario.name + "_k" +
                                            std::to_string(static_cast<int>(stiffness)) + "_s" +
                                            std::to_string(direction) + ".csv"
                                      : std::string();
  const LoopResult r = run_loop(scenario.contour(), direction, stiffness, 17, trace);
  std::printf("[closed loop] %-8s k=%-6.0f s=%+d: %s after %.2f s, contact %.4f, force RMS error "
              "%.3f N, max %.2f N, %d state changes, wall entries %d, edge entries %d\n",
              scenario.name, stiffness, direction, to_string(r.final_state), r.duration,
              r.contact_fraction, r.force_rms_error, r.force_max, r.changes,
              r.entries[static_cast<int>(FollowerState::wall_rising)],
              r.entries[static_cast<int>(FollowerState::edge_falling)]);
  RecordProperty("contact_fraction", std::to_string(r.contact_fraction));
  RecordProperty("force_rms_error", std::to_string(r.force_rms_error));
  ASSERT_EQ(r.final_state, FollowerState::done) << r.message;
  EXPECT_GE(r.contact_fraction, 0.99);
  EXPECT_LT(r.force_max, 6.0);
  EXPECT_LE(r.changes, 20);  // a handful per feature: no chatter
  // The tip ends on the final flat: disc centre at r above it, minus the penetration.
  EXPECT_NEAR(r.final_tip_z, scenario.final_surface_z + 0.003, 0.0012);
  const int walls = r.entries[static_cast<int>(FollowerState::wall_rising)];
  const int edges = r.entries[static_cast<int>(FollowerState::edge_falling)];
  if (scenario_index == 2) {
    EXPECT_GE(walls, 1);  // the rising wall is climbed in the wall state ...
    EXPECT_LE(walls, 2);  // ... without chatter
    EXPECT_GE(edges, 1);
    EXPECT_LE(edges, 2);
    EXPECT_LT(r.force_rms_error, 0.2);
  } else {
    EXPECT_EQ(walls, 0);
    EXPECT_EQ(edges, 0);
    EXPECT_LT(r.force_rms_error, scenario_index == 0 ? 0.05 : 0.2);
  }
  if (scenario_index == 1 || scenario_index == 3) {
    EXPECT_GE(r.entries[static_cast<int>(FollowerState::uphill)], 1);
    EXPECT_GE(r.entries[static_cast<int>(FollowerState::downhill)], 1);
  }
}

// Before the real plant: a force sensor with a 2 ms low-pass (~80 Hz) and drives lagging the
// command by 10 ms, on the stiff contact where lags matter most. Same defaults, same criteria.
TEST(ClosedLoopWithLags, DefaultsStillFollowEveryContour) {
  std::vector<Point> (*const contours[])() = {flat, slope30, step90, sinusoid};
  const char* names[] = {"flat", "slope30", "step90", "sinusoid"};
  for (int i = 0; i < 4; ++i) {
    for (double stiffness : {2.0e3, 2.0e4}) {
      const LoopResult r = run_loop(contours[i](), -1, stiffness, 23, "", 0.002, 0.010);
      std::printf("[closed loop, lags] %-8s k=%-6.0f: %s after %.2f s, contact %.4f, force RMS "
                  "error %.3f N, max %.2f N, %d state changes\n",
                  names[i], stiffness, to_string(r.final_state), r.duration, r.contact_fraction,
                  r.force_rms_error, r.force_max, r.changes);
      EXPECT_EQ(r.final_state, FollowerState::done) << names[i] << " " << r.message;
      EXPECT_GE(r.contact_fraction, 0.99) << names[i];
      EXPECT_LT(r.force_max, 6.0) << names[i];
      // On the wall the follower presses but never retreats (a retreat would reverse the pan
      // joint across its gear's backlash gap), so a stiff wall overshoots the setpoint more.
      EXPECT_LT(r.force_rms_error, i == 0 ? 0.05 : (i == 2 ? 0.45 : 0.25)) << names[i];
      EXPECT_LE(r.changes, 20) << names[i];
    }
  }
}

// A trapezoid bump 15 mm high with flanks of any angle up to 90 deg is followed to the end; the
// swapped-axis states take over on the steep flanks only.
TEST(ClosedLoopSlopes, EveryFlankAngleUpTo90Degrees) {
  for (double degrees : {20.0, 45.0, 60.0, 75.0, 90.0}) {
    const double run = 0.015 / std::tan(degrees * M_PI / 180.0);
    const std::vector<Point> bump = {{0.2, 0.0}, {0.06, 0.0}, {0.06 - run, 0.015},
                                     {-0.06 + run, 0.015}, {-0.06, 0.0}, {-0.2, 0.0}};
    const LoopResult r = run_loop(bump, -1, 1.0e4, 31, "", 0.002, 0.01);
    const int walls = r.entries[static_cast<int>(FollowerState::wall_rising)];
    const int edges = r.entries[static_cast<int>(FollowerState::edge_falling)];
    std::printf("[closed loop, bump] flanks %2.0f deg: %s, contact %.4f, force RMS error %.3f N, "
                "max %.2f N, wall %d, edge %d\n",
                degrees, to_string(r.final_state), r.contact_fraction, r.force_rms_error,
                r.force_max, walls, edges);
    EXPECT_EQ(r.final_state, FollowerState::done) << degrees << " " << r.message;
    EXPECT_GE(r.contact_fraction, 0.99) << degrees;
    EXPECT_LT(r.force_rms_error, 0.25) << degrees;
    EXPECT_LT(r.force_max, 4.0) << degrees;
    if (degrees <= 45.0) {
      EXPECT_EQ(walls + edges, 0) << degrees;
    }
    if (degrees >= 75.0) {
      EXPECT_EQ(walls, 1) << degrees;
      EXPECT_EQ(edges, 1) << degrees;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Contours, ClosedLoop,
                         ::testing::Combine(::testing::Values(0, 1, 2, 3),
                                            ::testing::Values(2.0e3, 2.0e4),
                                            ::testing::Values(-1, +1)));

}  // namespace
}  // namespace psdtrace

namespace psdtrace {
namespace {

// Margin sweep for tuning (not run by default: --gtest_also_run_disabled_tests): the step and
// the sinusoid over contact stiffness and drive lag with the default options.
TEST(ClosedLoopMargins, DISABLED_SweepStiffnessAndLag) {
  for (double stiffness : {2.0e3, 2.0e4, 5.0e4, 1.0e5, 2.0e5}) {
    for (double lag : {0.0, 0.01, 0.03}) {
      for (int which = 0; which < 2; ++which) {
        const LoopResult r =
            run_loop(which ? sinusoid() : step90(), -1, stiffness, 29, "", 0.002, lag);
        std::printf("[margin] %-8s k=%-7.0f drive lag %.3f s: %-20s contact %.4f, RMS %.3f N, "
                    "max %.2f N, %d changes\n",
                    which ? "sinusoid" : "step90", stiffness, lag, to_string(r.final_state),
                    r.contact_fraction, r.force_rms_error, r.force_max, r.changes);
      }
    }
  }
  // Which slope angles enter the wall states (trapezoid bump 15 mm high).
  for (double degrees : {30.0, 45.0, 55.0, 60.0, 65.0, 70.0, 75.0, 80.0, 85.0, 90.0}) {
    for (double stiffness : {2.0e3, 2.0e4}) {
      const double run = 0.015 / std::tan(degrees * M_PI / 180.0);
      const std::vector<Point> bump = {{0.2, 0.0}, {0.06, 0.0}, {0.06 - run, 0.015},
                                       {-0.06 + run, 0.015}, {-0.06, 0.0}, {-0.2, 0.0}};
      const LoopResult r = run_loop(bump, -1, stiffness, 31, "", 0.002, 0.01);
      std::printf("[slope %2.0f deg] k=%-6.0f %-12s RMS %.3f N, max %.2f N, uphill %d, downhill %d, "
                  "wall %d, edge %d\n",
                  degrees, stiffness, to_string(r.final_state), r.force_rms_error, r.force_max,
                  r.entries[static_cast<int>(FollowerState::uphill)],
                  r.entries[static_cast<int>(FollowerState::downhill)],
                  r.entries[static_cast<int>(FollowerState::wall_rising)],
                  r.entries[static_cast<int>(FollowerState::edge_falling)]);
    }
  }
  // Wall detection on the stiff step with lags, and false wall entries under noise.
  for (double rate_tau : {0.005, 0.01, 0.02}) {
    for (double rate_threshold : {30.0, 50.0}) {
      FollowerOptions o;
      o.rate_filter_time_constant = rate_tau;
      o.wall_rate_threshold = rate_threshold;
      const LoopResult r = run_loop(step90(), -1, 2.0e4, 23, "", 0.002, 0.010, o);
      int false_walls = 0;
      for (double sigma : {0.05, 0.1}) {
        for (int which = 0; which < 2; ++which) {
          const LoopResult n = run_loop(which ? sinusoid() : slope30(), -1, 2.0e4, 41, "", 0.002,
                                        0.010, o, sigma);
          false_walls += n.entries[static_cast<int>(FollowerState::wall_rising)];
        }
      }
      std::printf("[wall rate tau %.3f thr %.0f] step90 k=2e4 lags: %s RMS %.3f N, max %.2f N; "
                  "false wall entries (slope30, sinusoid, 0.05/0.1 N noise): %d\n",
                  rate_tau, rate_threshold, to_string(r.final_state), r.force_rms_error,
                  r.force_max, false_walls);
    }
  }
  // Press only (default) against a bounded retreat on the wall.
  for (double retreat : {0.0, 0.001, 0.003}) {
    for (double stiffness : {2.0e4, 5.0e4}) {
      for (double lag : {0.01, 0.03}) {
        FollowerOptions o;
        o.wall_retreat_speed = retreat;
        const LoopResult r = run_loop(step90(), -1, stiffness, 23, "", 0.002, lag, o);
        std::printf("[wall retreat %.3f] step90 k=%-6.0f lag %.2f: %-20s RMS %.3f N, max %.2f N, "
                    "%d changes\n",
                    retreat, stiffness, lag, to_string(r.final_state), r.force_rms_error,
                    r.force_max, r.changes);
      }
    }
  }
  // Sensor noise.
  for (double sigma : {0.02, 0.05, 0.1}) {
    for (int which = 0; which < 2; ++which) {
      const LoopResult r = run_loop(which ? sinusoid() : step90(), -1, 2.0e4, 37, "", 0.002, 0.01,
                                    FollowerOptions{}, sigma);
      std::printf("[noise %.2f N] %-8s: %-20s contact %.4f, RMS %.3f N, max %.2f N, %d changes\n",
                  sigma, which ? "sinusoid" : "step90", to_string(r.final_state),
                  r.contact_fraction, r.force_rms_error, r.force_max, r.changes);
    }
  }
  // The paper's single Ky for eq. 5 and eq. 6.
  for (double ky : {0.003}) {  // 0.0087 stalls at the foot of walls: rejected by validation
    FollowerOptions paper;
    paper.gain_uphill_brake = paper.gain_downhill_advance = ky;
    for (int which = 0; which < 3; ++which) {
      const LoopResult r = run_loop(which == 0 ? step90() : which == 1 ? sinusoid() : slope30(), -1,
                                    2.0e4, 29, "", 0.002, 0.01, paper);
      std::printf("[single Ky %.4f] %-8s: %-20s after %.2f s, contact %.4f, RMS %.3f N, max %.2f N, "
                  "%d changes\n",
                  ky, which == 0 ? "step90" : which == 1 ? "sinusoid" : "slope30",
                  to_string(r.final_state), r.duration, r.contact_fraction, r.force_rms_error,
                  r.force_max, r.changes);
    }
  }
}

}  // namespace
}  // namespace psdtrace
