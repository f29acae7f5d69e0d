#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <array>
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "psdtrace/error.hpp"
#include "psdtrace/kinematics.hpp"

using namespace psdtrace;

namespace {

Eigen::Vector2d random_joints(std::mt19937_64& rng, double lo0, double hi0, double lo1, double hi1) {
  return {std::uniform_real_distribution<double>(lo0, hi0)(rng),
          std::uniform_real_distribution<double>(lo1, hi1)(rng)};
}

Eigen::Matrix2d numeric_jacobian(const Arm& arm, const Eigen::Vector2d& q) {
  const double h = 1e-6;
  Eigen::Matrix2d j;
  for (int c = 0; c < 2; ++c) {
    Eigen::Vector2d plus = q, minus = q;
    plus[c] += h;
    minus[c] -= h;
    j.col(c) = (arm.forward(plus) - arm.forward(minus)) / (2 * h);
  }
  return j;
}

PanTiltArmOptions pan_tilt_options() {
  PanTiltArmOptions o;
  o.link_length = 0.35;
  o.pivot_height = 0.12;
  o.plane_x = 0.6;
  return o;
}

}  // namespace

TEST(PanTiltArm, ForwardIsThePivotPlusTheLinkInTheRobotFrame) {
  // Independent 3D construction: pivot on the linear axis, link along the pan/tilt direction.
  const auto o = pan_tilt_options();
  PanTiltArm arm(o);
  std::mt19937_64 rng(1);
  for (int trial = 0; trial < 500; ++trial) {
    const Eigen::Vector2d q = random_joints(rng, o.pan_min, o.pan_max, o.tilt_min, o.tilt_max);
    const Eigen::Vector3d pivot(arm.linear_axis(q), 0.0, o.pivot_height);
    const Eigen::Vector3d link = Eigen::AngleAxisd(q[0], Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(-q[1], Eigen::Vector3d::UnitY()) *
                                 Eigen::Vector3d(o.link_length, 0, 0);
    const Eigen::Vector3d tip = pivot + link;
    EXPECT_NEAR(tip.x(), o.plane_x, 1e-12);
    EXPECT_NEAR(tip.y(), arm.forward(q)[0], 1e-12);
    EXPECT_NEAR(tip.z(), arm.forward(q)[1], 1e-12);
    EXPECT_NEAR((arm.tool_axis(q) - link.normalized()).norm(), 0.0, 1e-12);
  }
}

TEST(Arms, JacobianMatchesFiniteDifferences) {
  PanTiltArm pan_tilt(pan_tilt_options());
  Planar2RArm planar(Planar2RArmOptions{});
  std::mt19937_64 rng(2);
  for (const Arm* arm : {static_cast<const Arm*>(&pan_tilt), static_cast<const Arm*>(&planar)}) {
    for (int trial = 0; trial < 1000; ++trial) {
      const Eigen::Vector2d q = random_joints(rng, -1.2, 1.2, -1.2, 1.2);
      EXPECT_LT((arm->jacobian(q) - numeric_jacobian(*arm, q)).cwiseAbs().maxCoeff(), 1e-8);
    }
  }
}

TEST(PanTiltArm, InverseOfForwardIsIdentity) {
  const auto o = pan_tilt_options();
  PanTiltArm arm(o);
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 2000; ++trial) {
    const Eigen::Vector2d q = random_joints(rng, o.pan_min, o.pan_max, o.tilt_min, o.tilt_max);
    Eigen::Vector2d back;
    ASSERT_TRUE(arm.inverse(arm.forward(q), back));
    EXPECT_NEAR((back - q).norm(), 0.0, 1e-9);
  }
}

TEST(PanTiltArm, UnreachableAndOutOfLimitsAreRefused) {
  auto o = pan_tilt_options();
  PanTiltArm arm(o);
  Eigen::Vector2d q(7.0, 7.0);
  EXPECT_FALSE(arm.inverse({0.0, o.pivot_height + 0.36}, q));  // above the link's reach
  EXPECT_FALSE(arm.inverse({0.3, o.pivot_height + 0.2}, q));   // y^2 + dz^2 > l^2
  EXPECT_FALSE(arm.inverse({NAN, 0.0}, q));
  EXPECT_EQ(q, Eigen::Vector2d(7.0, 7.0));
  o.pan_max = 0.2;
  PanTiltArm limited(o);
  EXPECT_FALSE(limited.inverse(limited.forward({0.3, 0.0}), q));
  EXPECT_TRUE(limited.inverse(limited.forward({0.1, 0.0}), q));
  o = pan_tilt_options();
  o.linear_axis_max = 0.3;  // the pivot must stay at x <= 0.3, i.e. l cos(phi) cos(theta) >= 0.3
  PanTiltArm short_rail(o);
  EXPECT_TRUE(short_rail.inverse(short_rail.forward({0.0, 0.0}), q));
  EXPECT_FALSE(short_rail.inverse(short_rail.forward({0.8, 0.0}), q));
}

TEST(PanTiltArm, SensorAxesAreTheProjectedPanAndTiltDirections) {
  PanTiltArm arm(pan_tilt_options());
  std::mt19937_64 rng(4);
  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::Vector2d q = random_joints(rng, -1.0, 1.0, -1.0, 1.0);
    // Pan axis: d(tool_axis)/d(theta) normalised; tilt axis: d(tool_axis)/d(phi).
    const double h = 1e-6;
    const Eigen::Vector3d pan = (arm.tool_axis(q + Eigen::Vector2d(h, 0)) -
                                 arm.tool_axis(q - Eigen::Vector2d(h, 0))).normalized();
    const Eigen::Vector3d tilt = (arm.tool_axis(q + Eigen::Vector2d(0, h)) -
                                  arm.tool_axis(q - Eigen::Vector2d(0, h))).normalized();
    const Eigen::Matrix2d axes = arm.sensor_axes(q);
    EXPECT_NEAR(axes(0, 0), pan.y(), 1e-8);
    EXPECT_NEAR(axes(1, 0), pan.z(), 1e-8);
    EXPECT_NEAR(axes(0, 1), tilt.y(), 1e-8);
    EXPECT_NEAR(axes(1, 1), tilt.z(), 1e-8);
    // tool_angle is the closest rotation to the axes matrix (polar decomposition).
    Eigen::JacobiSVD<Eigen::Matrix2d> svd(axes, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::Matrix2d r = svd.matrixU() * svd.matrixV().transpose();
    EXPECT_NEAR(arm.tool_angle(q), std::atan2(r(1, 0), r(0, 0)), 1e-10);
  }
  EXPECT_NEAR(arm.tool_angle({0.0, 0.0}), 0.0, 1e-15);
  EXPECT_TRUE(arm.sensor_axes({0.0, 0.0}).isIdentity(1e-15));
}

TEST(Kinematics, LedPositionIsTheToolCentrePlusTheOffsetTurnedByThePolarRotation) {
  PanTiltArm arm(pan_tilt_options());
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::Vector2d q = random_joints(rng, -1.1, 1.1, -1.1, 1.1);
    const Eigen::Vector2d offset = random_joints(rng, -0.05, 0.05, -0.05, 0.05);
    // Independent reference: the rotation part of the sensor axes (polar decomposition by SVD).
    Eigen::JacobiSVD<Eigen::Matrix2d> svd(arm.sensor_axes(q), Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::Matrix2d r = svd.matrixU() * svd.matrixV().transpose();
    const Eigen::Vector2d expected = arm.forward(q) + r * offset;
    const Eigen::Vector2d led = led_position(arm, q, offset);
    EXPECT_LT((led - expected).norm(), 1e-12);
    EXPECT_EQ(tool_point_position(arm, q, offset), led);  // the older name is the same function
    EXPECT_LT((tool_centre_from_led(arm, q, led, offset) - arm.forward(q)).norm(), 1e-15);
    // The precomputed-trig form of the plant: the same pose to rounding.
    const PanTiltArm::Trig trig = PanTiltArm::trig(q);
    const ToolRotation fast = PanTiltArm::tool_rotation_from(trig);
    const ToolRotation slow = ToolRotation::of(arm.tool_angle(q));
    EXPECT_NEAR(fast.c, slow.c, 4e-16);
    EXPECT_NEAR(fast.s, slow.s, 4e-16);
    EXPECT_LT((led_position(arm.forward_from(trig), fast, offset) - led).norm(), 1e-16);
  }
  // The planar arm: tool_angle = q0 + q1.
  Planar2RArm planar{Planar2RArmOptions{}};
  const Eigen::Vector2d q(0.4, -1.1), offset(0.01, 0.02);
  const double a = 0.4 - 1.1;
  const Eigen::Vector2d expected =
      planar.forward(q) + Eigen::Vector2d(std::cos(a) * 0.01 - std::sin(a) * 0.02, std::sin(a) * 0.01 + std::cos(a) * 0.02);
  EXPECT_LT((led_position(planar, q, offset) - expected).norm(), 1e-16);
}

TEST(Planar2RArm, InverseOfForwardIsIdentityOnItsElbowBranch) {
  for (bool positive : {true, false}) {
    Planar2RArmOptions o;
    o.elbow_positive = positive;
    Planar2RArm arm(o);
    std::mt19937_64 rng(positive ? 6 : 7);
    for (int trial = 0; trial < 2000; ++trial) {
      Eigen::Vector2d q = random_joints(rng, -2.5, 2.5, 0.05, 2.8);
      if (!positive) q[1] = -q[1];
      Eigen::Vector2d back;
      ASSERT_TRUE(arm.inverse(arm.forward(q), back));
      EXPECT_NEAR((back - q).norm(), 0.0, 1e-8) << q.transpose();
    }
  }
}

TEST(Planar2RArm, GeometryAndUnreachable) {
  Planar2RArmOptions o;
  Planar2RArm arm(o);
  const Eigen::Vector2d down = arm.forward({0.0, 0.0});  // hanging straight down
  EXPECT_NEAR(down[0], o.base_y, 1e-15);
  EXPECT_NEAR(down[1], o.base_z - o.upper_length - o.lower_length, 1e-15);
  EXPECT_NEAR(arm.tool_angle({0.3, 0.4}), 0.7, 1e-15);
  const Eigen::Matrix2d axes = arm.sensor_axes({0.3, 0.4});
  EXPECT_NEAR(axes(0, 0), std::cos(0.7), 1e-15);
  EXPECT_NEAR(axes(1, 0), std::sin(0.7), 1e-15);
  Eigen::Vector2d q;
  EXPECT_FALSE(arm.inverse({o.base_y + 0.6, o.base_z}, q));   // beyond l1 + l2
  EXPECT_FALSE(arm.inverse({o.base_y + 0.01, o.base_z}, q));  // inside |l1 - l2|
}

TEST(Kinematics, JointRatesSolveTheVelocityAndRefuseSingularities) {
  PanTiltArm pan_tilt(pan_tilt_options());
  Planar2RArm planar(Planar2RArmOptions{});
  std::mt19937_64 rng(8);
  std::normal_distribution<double> speed(0.0, 0.1);
  for (int trial = 0; trial < 500; ++trial) {
    const Eigen::Vector2d q = random_joints(rng, -1.0, 1.0, 0.2, 1.0);
    const Eigen::Vector2d v(speed(rng), speed(rng));
    for (const Arm* arm : {static_cast<const Arm*>(&pan_tilt), static_cast<const Arm*>(&planar)}) {
      Eigen::Vector2d rates;
      ASSERT_TRUE(joint_rates_from_velocity(*arm, q, v, rates));
      EXPECT_NEAR((arm->jacobian(q) * rates - v).norm(), 0.0, 1e-12);
    }
  }
  Eigen::Vector2d rates(5.0, 5.0);
  EXPECT_FALSE(joint_rates_from_velocity(planar, {0.3, 0.0}, {0.1, 0.0}, rates));  // stretched
  EXPECT_FALSE(joint_rates_from_velocity(pan_tilt, {0.3, 1.5707963267948966}, {0.1, 0.0}, rates));
  EXPECT_EQ(rates, Eigen::Vector2d(5.0, 5.0));
}

TEST(Kinematics, EncoderCountsToJointAngleUsesTheGearRatio) {
  // One motor revolution of a 4096-count encoder behind a 100:1 gear is 1/100 joint revolution.
  EXPECT_NEAR(encoder_counts_to_joint_angle(4096, 4096, 100.0), 2 * M_PI / 100.0, 1e-15);
  EXPECT_NEAR(encoder_counts_to_joint_angle(-2048, 4096, 50.0), -M_PI / 50.0, 1e-15);
  Eigen::VectorXd counts(2), angles(2);
  counts << 0, 1000;
  encoder_counts_to_joint_angle_batch(counts, 1000, 2.0, angles);
  EXPECT_NEAR(angles[1], M_PI, 1e-15);
  EXPECT_THROW(encoder_counts_to_joint_angle_batch(counts, 0, 2.0, angles), InvalidArgument);
  EXPECT_THROW(encoder_counts_to_joint_angle_batch(counts, 10, -1.0, angles), InvalidArgument);
}

TEST(Kinematics, CountsToJointPositionAndForceAreTheSensorModelsInverted) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const double counts = std::round(1e5 * unit(rng));
    const double cpr = 64.0 + std::round(2000.0 * std::abs(unit(rng))), gear = 1.0 + 99.0 * std::abs(unit(rng));
    const double lead = 0.001 + 0.02 * std::abs(unit(rng));
    // One joint revolution is cpr * gear counts and moves the joint by the travel per revolution.
    EXPECT_NEAR(encoder_counts_to_joint_position(counts, cpr, gear, lead), lead * (counts / (cpr * gear)),
                1e-15 * std::abs(counts) * lead);
    EXPECT_EQ(encoder_counts_to_joint_angle(counts, cpr, gear),
              encoder_counts_to_joint_position(counts, cpr, gear, 2.0 * M_PI));
    // Force: F_s = M (c - c0), then F = A^-T F_s, i.e. A^T F = F_s.
    const std::array<std::int32_t, 2> c{{static_cast<std::int32_t>(2000 * unit(rng)), static_cast<std::int32_t>(2000 * unit(rng))}};
    const std::array<double, 4> m{{0.01 + 0.001 * unit(rng), 0.001 * unit(rng), 0.001 * unit(rng), 0.01 + 0.001 * unit(rng)}};
    const std::array<double, 2> c0{{5.0 * unit(rng), 5.0 * unit(rng)}};
    Eigen::Matrix2d gain;
    gain << m[0], m[1], m[2], m[3];
    const Eigen::Vector2d sensed = force_counts_to_newton(c, m, c0);
    EXPECT_LT((sensed - gain * Eigen::Vector2d(c[0] - c0[0], c[1] - c0[1])).norm(), 1e-12);
    Eigen::Matrix2d axes;
    axes << 1.0 + 0.2 * unit(rng), 0.3 * unit(rng), 0.3 * unit(rng), 1.0 + 0.2 * unit(rng);
    const Eigen::Vector2d robot = sensor_force_to_robot(axes, sensed);
    EXPECT_LT((axes.transpose() * robot - sensed).norm(), 1e-12 * (1.0 + sensed.norm()));
  }
}

TEST(Kinematics, BatchInverseNamesTheUnreachableRow) {
  PanTiltArm arm(pan_tilt_options());
  RowMatrixX2d tips(3, 2), joints(3, 2);
  tips << 0.0, 0.12, 0.05, 0.2, 5.0, 5.0;
  try {
    inverse_batch(arm, tips, joints);
    FAIL();
  } catch (const InvalidArgument& error) {
    EXPECT_NE(std::string(error.what()).find("row 2"), std::string::npos) << error.what();
  }
}

TEST(Arms, BadOptionsNameTheField) {
  auto expect_field = [](auto make, const std::string& field) {
    try {
      make();
      FAIL() << "accepted bad " << field;
    } catch (const InvalidArgument& error) {
      EXPECT_EQ(std::string(error.what()).rfind(field, 0), 0u) << error.what();
    }
  };
  expect_field([] { auto o = pan_tilt_options(); o.link_length = 0; PanTiltArm a(o); }, "link_length");
  expect_field([] { auto o = pan_tilt_options(); o.pan_max = 2.0; PanTiltArm a(o); }, "pan_max");
  expect_field([] { auto o = pan_tilt_options(); o.tilt_max = -1.3; PanTiltArm a(o); }, "tilt_max");
  expect_field([] { auto o = pan_tilt_options(); o.plane_x = NAN; PanTiltArm a(o); }, "plane_x");
  expect_field([] { auto o = pan_tilt_options(); o.linear_axis_max = -2; PanTiltArm a(o); }, "linear_axis_max");
  expect_field([] { Planar2RArmOptions o; o.lower_length = -1; Planar2RArm a(o); }, "lower_length");
  expect_field([] { Planar2RArmOptions o; o.elbow_max = -4; Planar2RArm a(o); }, "elbow_max");
}
