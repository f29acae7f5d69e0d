#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "psdtrace/error.hpp"
#include "psdtrace/sim/contact.hpp"

using psdtrace::ContactModel;
using psdtrace::ContactOptions;
using psdtrace::Contour;

namespace {
Contour flat_floor() {
  psdtrace::RowMatrixX2d points(2, 2);
  points << 0.12, 0.0, -0.12, 0.0;
  return Contour(points);
}
}  // namespace

TEST(SimContact, StaticForceIsStiffnessTimesPenetration) {
  ContactOptions options;
  const ContactModel model(flat_floor(), options);
  for (double penetration : {1e-6, 1e-4, 1e-3}) {
    const auto result = model.evaluate(Eigen::Vector2d(0.01, options.tool_radius - penetration), Eigen::Vector2d::Zero());
    ASSERT_TRUE(result.in_contact);
    EXPECT_NEAR(result.force.y(), options.stiffness * penetration, 1e-9);  // pushes up: Fz > 0
    EXPECT_NEAR(result.force.x(), 0.0, 1e-12);
    EXPECT_NEAR(result.deepest().penetration, penetration, 1e-15);
    EXPECT_NEAR(result.deepest().point.y(), 0.0, 1e-15);
  }
}

TEST(SimContact, NoForceOutOfContact) {
  const ContactOptions options;
  const ContactModel model(Contour::sinusoid(), options);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> ys(-0.1, 0.1), lift(1e-6, 0.02), vs(-0.05, 0.05);
  for (int trial = 0; trial < 1000; ++trial) {
    const double y = ys(rng);
    const Eigen::Vector2d normal_dir(0, 1);
    const Eigen::Vector2d p(y, 0.02 * std::sin(2 * M_PI * y / (0.2 / 1.5)) + options.tool_radius / std::cos(0.8) + lift(rng));
    if (model.contour().signed_distance(p) <= options.tool_radius) continue;
    const auto result = model.evaluate(p, Eigen::Vector2d(vs(rng), vs(rng)));
    EXPECT_FALSE(result.in_contact);
    EXPECT_EQ(result.force.norm(), 0.0);
  }
}

TEST(SimContact, NeverPullsAndDampingAddsWhenPressing) {
  ContactOptions options;
  options.damping = 100.0;
  const ContactModel model(flat_floor(), options);
  const Eigen::Vector2d p(0.0, options.tool_radius - 1e-4);
  const double static_force = options.stiffness * 1e-4;
  EXPECT_NEAR(model.evaluate(p, Eigen::Vector2d(0, -0.01)).force.y(), static_force + 1.0, 1e-9);
  // Leaving fast: k delta + c delta_dot < 0 is clamped to 0 (no adhesion).
  const auto leaving = model.evaluate(p, Eigen::Vector2d(0, 0.5));
  EXPECT_EQ(leaving.force.y(), 0.0);
  EXPECT_EQ(leaving.force.x(), 0.0);
}

TEST(SimContact, FrictionOpposesSlidingWithRegularisedCoulomb) {
  ContactOptions options;
  options.damping = 0.0;
  options.friction_coefficient = 0.3;
  const ContactModel model(flat_floor(), options);
  const Eigen::Vector2d p(0.0, options.tool_radius - 2e-4);
  const double normal = options.stiffness * 2e-4;
  for (double speed : {-0.05, -0.002, -1e-4, 1e-4, 0.002, 0.05}) {
    const auto result = model.evaluate(p, Eigen::Vector2d(speed, 0.0));
    const double expected = -0.3 * normal * speed / std::sqrt(speed * speed + 1e-6);
    EXPECT_NEAR(result.force.x(), expected, 1e-12);
    EXPECT_LT(result.force.x() * speed, 0.0);  // opposes sliding
    EXPECT_NEAR(result.force.y(), normal, 1e-12);
  }
  EXPECT_NEAR(std::abs(model.evaluate(p, Eigen::Vector2d(0.05, 0)).force.x()), 0.3 * normal, 0.3 * normal * 2e-4);
  EXPECT_EQ(model.evaluate(p, Eigen::Vector2d(0.0, 0.0)).force.x(), 0.0);
}

TEST(SimContact, ConvexCornerPushesAlongTheRadius) {
  ContactOptions options;
  options.damping = 0.0;
  options.friction_coefficient = 0.0;
  const ContactModel model(Contour::step90(), options);
  const double top = 0.03 - 0.03 * 0.08 / 0.22;
  const Eigen::Vector2d corner(0.04, top);
  const Eigen::Vector2d direction = Eigen::Vector2d(1.0, 2.0).normalized();
  const Eigen::Vector2d centre = corner + (options.tool_radius - 3e-4) * direction;
  const auto result = model.evaluate(centre, Eigen::Vector2d::Zero());
  ASSERT_EQ(result.contact_count, 1u);
  EXPECT_TRUE(result.deepest().at_vertex);
  EXPECT_NEAR((result.force - options.stiffness * 3e-4 * direction).norm(), 0.0, 1e-9);
}

TEST(SimContact, ConcaveCornerPushesFromBothFaces) {
  ContactOptions options;
  options.damping = 0.0;
  options.friction_coefficient = 0.0;
  const ContactModel model(Contour::step90(), options);
  const double floor = -0.03 * 0.08 / 0.22;
  const auto result = model.evaluate(Eigen::Vector2d(0.04 + 0.0049, floor + 0.0048), Eigen::Vector2d::Zero());
  ASSERT_EQ(result.contact_count, 2u);
  EXPECT_NEAR(result.force.x(), options.stiffness * 1e-4, 1e-9);   // wall pushes towards +y
  EXPECT_NEAR(result.force.y(), options.stiffness * 2e-4, 1e-9);   // floor pushes up
}

TEST(SimContact, BadOptionsNameTheField) {
  ContactOptions options;
  options.tool_radius = 0.0;
  try {
    ContactModel(flat_floor(), options);
    FAIL();
  } catch (const psdtrace::InvalidArgument& error) {
    EXPECT_NE(std::string(error.what()).find("tool_radius"), std::string::npos);
  }
  options = ContactOptions();
  options.friction_smoothing_velocity = -1;
  EXPECT_THROW(ContactModel(flat_floor(), options), psdtrace::InvalidArgument);
}
