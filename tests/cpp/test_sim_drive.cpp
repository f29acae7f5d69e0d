#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "psdtrace/error.hpp"
#include "psdtrace/sim/drive.hpp"

using psdtrace::Drive;
using psdtrace::DriveOptions;

namespace {

DriveOptions geared(double plus, double minus) {
  DriveOptions o;
  o.gear_ratio = 50.0;
  o.encoder_counts_per_revolution = 512;
  o.max_motor_speed = 300.0;
  o.max_motor_acceleration = 5.0e3;
  o.deadband_plus = plus;
  o.deadband_minus = minus;
  return o;
}

double count_step(const DriveOptions& o) {
  return 2.0 * M_PI / (o.encoder_counts_per_revolution * o.gear_ratio);
}

}  // namespace

TEST(Drive, WithoutBacklashTheEncoderIsTheJointWithinOneCount) {
  const auto o = geared(0.0, 0.0);
  Drive drive(o);
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> command(-4.0, 4.0);
  double wanted = 0.0;
  for (int k = 0; k < 20000; ++k) {
    if (k % 200 == 0) wanted = command(rng);
    drive.step(wanted, 1e-4);
    const double error = drive.joint_angle() - drive.encoder_joint_angle();
    ASSERT_GE(error, -1e-12) << k;  // counts are floored: the encoder never leads
    ASSERT_LT(error, count_step(o)) << k;
    ASSERT_NEAR(drive.joint_angle() * o.gear_ratio, drive.motor_angle(), 1e-9);
  }
}

TEST(Drive, OneWayMotionSettlesAtTheDeadbandLead) {
  const double plus = 0.008, minus = -0.004;  // [rad] at the joint
  const auto o = geared(plus, minus);
  Drive drive(o);
  for (int k = 0; k < 5000; ++k) drive.step(0.5, 1e-4);  // up: the joint lags by d+
  EXPECT_NEAR(drive.encoder_joint_angle() - drive.joint_angle(), plus, count_step(o));
  EXPECT_NEAR(drive.gap_position(), plus, 1e-12);
  EXPECT_NEAR(drive.joint_rate(), 0.5, 1e-9);
  for (int k = 0; k < 10000; ++k) drive.step(-0.5, 1e-4);  // down: the joint leads by -d-
  EXPECT_NEAR(drive.encoder_joint_angle() - drive.joint_angle(), minus, count_step(o));
  EXPECT_NEAR(drive.gap_position(), minus, 1e-12);
}

TEST(Drive, OnReversalTheJointStandsStillWhileTheMotorCrossesTheGap) {
  const double plus = 0.01, minus = -0.01;
  const auto o = geared(plus, minus);
  Drive drive(o);
  for (int k = 0; k < 3000; ++k) drive.step(1.0, 1e-4);
  // The motor decelerates within its limit; the joint follows until the motor turns back.
  while (drive.motor_speed() > 0.0) drive.step(-1.0, 1e-4);
  const double joint_at_reversal = drive.joint_angle();
  const double motor_at_reversal = drive.motor_angle();
  EXPECT_NEAR(drive.gap_position(), plus, 1e-6);
  int still_steps = 0;
  while (drive.gap_position() > minus + 1e-12 && still_steps < 100000) {
    drive.step(-1.0, 1e-4);
    if (drive.gap_position() > minus + 1e-12) {
      ASSERT_EQ(drive.joint_angle(), joint_at_reversal);
      ++still_steps;
    }
  }
  // The motor turned the whole gap (times N) while the joint held; the encoder saw all of it.
  EXPECT_GT(still_steps, 10);
  EXPECT_NEAR((motor_at_reversal - drive.motor_angle()) / o.gear_ratio, plus - minus, 2e-4);
  for (int k = 0; k < 2000; ++k) drive.step(-1.0, 1e-4);
  EXPECT_LT(drive.joint_angle(), joint_at_reversal - 0.1);
}

TEST(Drive, SpeedAndAccelerationLimitsHold) {
  const auto o = geared(0.002, -0.002);
  Drive drive(o);
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> command(-50.0, 50.0);  // far beyond max speed / N
  const double dt = 2e-4;
  double wanted = 0.0, previous_speed = 0.0, peak = 0.0;
  for (int k = 0; k < 50000; ++k) {
    if (k % 500 == 0) wanted = command(rng);
    drive.step(wanted, dt);
    EXPECT_LE(std::abs(drive.motor_speed()), o.max_motor_speed + 1e-9);
    EXPECT_LE(std::abs(drive.motor_speed() - previous_speed), o.max_motor_acceleration * dt + 1e-9);
    peak = std::max(peak, std::abs(drive.motor_speed()));
    previous_speed = drive.motor_speed();
  }
  EXPECT_NEAR(peak, o.max_motor_speed, 1e-9);  // the limit is reached, not undershot
}

TEST(Drive, StartsWhereTheOptionsSay) {
  auto o = geared(0.01, -0.02);
  o.initial_joint_angle = 0.4;
  o.initial_gap_position = -0.015;
  Drive drive(o);
  EXPECT_DOUBLE_EQ(drive.joint_angle(), 0.4);
  EXPECT_NEAR(drive.gap_position(), -0.015, 1e-14);
  EXPECT_NEAR(drive.motor_angle(), o.gear_ratio * 0.385, 1e-12);
  drive.step(0.0, -1.0);  // a bad dt changes nothing
  drive.step(NAN, 1e-3);  // a bad command means stop
  EXPECT_DOUBLE_EQ(drive.joint_angle(), 0.4);
}

TEST(Drive, DynamicGapFloatsUnderTorqueAndIsKinematicWhenHeavilyDamped) {
  // Heavily damped, light joint: the same as the kinematic model.
  auto kinematic = geared(0.01, -0.01);
  auto damped = kinematic;
  damped.dynamic_gap = true;
  damped.joint_inertia = 1e-7;
  damped.joint_viscous_friction = 10.0;
  Drive a(kinematic), b(damped);
  for (int k = 0; k < 20000; ++k) {
    const double command = std::sin(k * 1e-3) * 0.8;
    a.step(command, 1e-4);
    b.step(command, 1e-4);
    ASSERT_NEAR(a.joint_angle(), b.joint_angle(), 1e-9) << k;
  }
  // A torque pulling the joint ahead (gravity on a descending joint): moving up, the joint rests
  // on the far edge of the gap and leads the gear instead of lagging it.
  auto pulled = kinematic;
  pulled.dynamic_gap = true;
  Drive c(pulled);
  for (int k = 0; k < 20000; ++k) c.step(0.3, 1e-4, 0.5);
  EXPECT_NEAR(c.gap_position(), -0.01, 1e-12);
  EXPECT_NEAR(c.joint_rate(), 0.3, 1e-9);
  // Torque and motion both downward: the joint now leads downward, on the other edge.
  for (int k = 0; k < 20000; ++k) c.step(-0.3, 1e-4, -0.5);
  EXPECT_NEAR(c.gap_position(), 0.01, 1e-12);
  EXPECT_NEAR(c.joint_rate(), -0.3, 1e-9);
  // Released inside the gap with no torque, it coasts to rest by viscous friction.
  auto coast = pulled;
  coast.initial_gap_position = 0.0;
  Drive d(coast);
  for (int k = 0; k < 30000; ++k) d.step(0.0, 1e-4, k < 10 ? 0.01 : 0.0);  // 3 s = 30 J/c
  const double rest = d.joint_angle();
  for (int k = 0; k < 1000; ++k) d.step(0.0, 1e-4);
  EXPECT_NEAR(rest, 0.01 * 1e-3 / 1e-2, 1e-5);  // impulse / damping = 0.001 rad
  EXPECT_NEAR(d.joint_angle(), rest, 1e-12);
  EXPECT_EQ(d.motor_angle(), 0.0);  // the gear never moved: the joint floated in the gap
}

TEST(Drive, VelocityLoopTimeConstantIsFirstOrder) {
  auto o = geared(0.0, 0.0);
  o.max_motor_acceleration = 1e9;  // not the limit here
  o.velocity_time_constant = 0.01;
  Drive drive(o);
  for (int k = 0; k < 100; ++k) drive.step(2.0, 1e-4);  // t = tau
  EXPECT_NEAR(drive.motor_speed(), 2.0 * o.gear_ratio * (1.0 - std::exp(-1.0)), 1e-9);
  for (int k = 0; k < 900; ++k) drive.step(2.0, 1e-4);  // t = 10 tau
  EXPECT_NEAR(drive.motor_speed(), 2.0 * o.gear_ratio * (1.0 - std::exp(-10.0)), 1e-9);
  o.max_motor_acceleration = 1e3;  // now the limit is tighter than the loop
  Drive limited(o);
  limited.step(2.0, 1e-3);
  EXPECT_NEAR(limited.motor_speed(), 1.0, 1e-12);
}

TEST(Drive, CoulombFrictionHoldsTheJointInTheGapUntilTheTorqueExceedsIt) {
  auto o = geared(0.02, -0.02);
  o.dynamic_gap = true;
  o.joint_inertia = 1e-3;
  o.joint_viscous_friction = 0.0;
  o.joint_coulomb_friction = 0.05;
  Drive held(o), pushed(o);
  for (int k = 0; k < 1000; ++k) held.step(0.0, 1e-4, 0.049);
  EXPECT_EQ(held.joint_angle(), 0.0);
  EXPECT_EQ(held.joint_rate(), 0.0);
  for (int k = 0; k < 100; ++k) pushed.step(0.0, 1e-4, 0.06);  // net 0.01 N m for 10 ms
  EXPECT_NEAR(pushed.joint_rate(), 0.01 / 1e-3 * 0.01, 1e-9);
  // x = a t^2 / 2 (semi-implicit Euler: a dt^2 n(n+1)/2)
  EXPECT_NEAR(pushed.joint_angle(), 10.0 * 1e-8 * 100 * 101 / 2, 1e-12);
}

TEST(Drive, BadOptionsNameTheField) {
  auto expect_field = [](DriveOptions o, const std::string& field) {
    try {
      Drive d(o);
      FAIL() << "accepted bad " << field;
    } catch (const psdtrace::InvalidArgument& error) {
      EXPECT_EQ(std::string(error.what()).rfind(field, 0), 0u) << error.what();
    }
  };
  DriveOptions o;
  o.gear_ratio = 0;
  expect_field(o, "gear_ratio");
  o = DriveOptions{};
  o.encoder_counts_per_revolution = 0;
  expect_field(o, "encoder_counts_per_revolution");
  o = DriveOptions{};
  o.max_motor_speed = -1;
  expect_field(o, "max_motor_speed");
  o = DriveOptions{};
  o.max_motor_acceleration = INFINITY;
  expect_field(o, "max_motor_acceleration");
  o = DriveOptions{};
  o.deadband_minus = 0.1;
  expect_field(o, "deadband_minus");
  o = geared(0.01, -0.01);
  o.initial_gap_position = 0.02;
  expect_field(o, "initial_gap_position");
  o = DriveOptions{};
  o.dynamic_gap = true;
  o.joint_inertia = 0;
  expect_field(o, "joint_inertia");
  o = DriveOptions{};
  o.dynamic_gap = true;
  o.joint_coulomb_friction = -1;
  expect_field(o, "joint_coulomb_friction");
  o = DriveOptions{};
  o.velocity_time_constant = -0.1;
  expect_field(o, "velocity_time_constant");
}
