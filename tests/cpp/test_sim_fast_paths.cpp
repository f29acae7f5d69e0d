// The simulator's per-substep shortcuts (issue 18) against the plain computations they replace:
// the joints' sin/cos carried by rotation, the in-place contact, the LED rotation without
// atan2, the spot without its apparent position, the whole-order Lambertian pattern, the batched
// raw frames, the inline drive and force filter steps, the conditioning test without roots.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <Eigen/SVD>

#include "psdtrace/kinematics.hpp"
#include "psdtrace/sim/contact.hpp"
#include "psdtrace/sim/plant.hpp"
#include "psdtrace/sim/psd_camera.hpp"

using namespace psdtrace;

TEST(SimFastPaths, PlantTruthStaysOnTheArmsKinematicsOverARun) {
  // The plant carries the joints' sin/cos from substep to substep by a rotation: its tool
  // centre and LED must stay the kinematics of its joints (libm) to rounding, whatever the
  // joints do (random rate commands, both signs, rests in the gaps).
  for (const bool fast : {true, false}) {
    PlantOptions options = PlantOptions::preset("paper");
    options.fast_psd = fast;
    Plant plant(options, Contour::sinusoid());
    plant.reset_at(Eigen::Vector2d(0.05, 0.03));
    const PanTiltArm& arm = plant.arm();
    const Eigen::Vector2d offset(options.led_offset_y, options.led_offset_z);
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> rate(-1.0, 1.0);
    PlantFrame frame;
    PlantTruth truth;
    Eigen::Vector3d command(0.0, 0.0, 0.0);
    for (int tick = 0; tick < 3000; ++tick) {
      if (tick % 50 == 0) command = Eigen::Vector3d(0.0, 0.3 * rate(rng), 0.2 * rate(rng));
      plant.step(command, frame, truth);
      ASSERT_LT((truth.tool_centre - arm.forward(truth.joints)).norm(), 1e-15) << "tick " << tick;
      ASSERT_LT((truth.led_position - led_position(arm, truth.joints, offset)).norm(), 1e-15) << "tick " << tick;
      ASSERT_NEAR(truth.tool_angle, arm.tool_angle(truth.joints), 1e-15);
    }
  }
}

TEST(SimFastPaths, InPlaceContactEqualsTheReturnedOne) {
  const Contour contour = Contour::step90();
  const ContactModel model(contour, ContactOptions());
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> y(-0.1, 0.1), z(-0.02, 0.03), v(-0.05, 0.05);
  TouchCache a, b;
  ContactResult in_place;
  in_place.contacts[0].penetration = 123.0;  // stale content: overwritten or reset
  for (int k = 0; k < 5000; ++k) {
    const Eigen::Vector2d p(y(rng), z(rng)), velocity(v(rng), v(rng));
    const ContactResult returned = model.evaluate_cached(p, velocity, a);
    model.evaluate_cached(p, velocity, b, in_place);
    const ContactResult plain = model.evaluate(p, velocity);
    ASSERT_EQ(returned.contact_count, in_place.contact_count);
    ASSERT_EQ(plain.contact_count, in_place.contact_count);
    EXPECT_EQ(returned.force, in_place.force);
    EXPECT_EQ(plain.force, in_place.force);
    EXPECT_EQ(returned.in_contact, in_place.in_contact);
    for (std::size_t c = 0; c < in_place.contact_count; ++c) {
      EXPECT_EQ(returned.contacts[c].point, in_place.contacts[c].point);
      EXPECT_EQ(returned.contacts[c].penetration, in_place.contacts[c].penetration);
    }
    if (!in_place.in_contact) EXPECT_EQ(in_place.deepest().penetration, 0.0);  // the default point
  }
}

TEST(SimFastPaths, SpotCurrentsAndTheWholeOrderPatternMatchTheFullSpot) {
  for (const char* preset : {"paper", "typical"}) {
    for (const double order : {0.0, 1.0, 6.0, 10.0, 2.5}) {
      PsdCameraOptions options = PsdCameraOptions::preset(preset);
      options.lambertian_order = order;
      const PsdCamera camera(options);
      std::mt19937_64 rng(5);
      std::uniform_real_distribution<double> y(-0.1, 0.1), z(-0.04, 0.04), a(-0.5, 0.5);
      for (int k = 0; k < 200; ++k) {
        const LedPose led{{y(rng), z(rng)}, PsdCamera::led_axis(a(rng), a(rng))};
        const PsdSpot full = camera.spot(led), currents = camera.spot_currents(led);
        EXPECT_EQ(full.currents, currents.currents);
        EXPECT_EQ(full.power, currents.power);
        // cos^n by squaring against pow (independent): a few ulp.
        if (full.cos_led > 0.0) {
          const double expected = options.optical_transmission * options.led_radiant_intensity *
                                  (order > 0.0 ? std::pow(full.cos_led, order) : 1.0);
          const Eigen::Vector3d to_lens(options.camera_distance, options.optical_axis_y - led.position.x(),
                                        options.optical_axis_z - led.position.y());
          const double d = to_lens.norm();
          const double area = 0.25 * M_PI * options.aperture_diameter * options.aperture_diameter;
          EXPECT_NEAR(full.power, expected * area * (options.camera_distance / d) / (d * d), 1e-13 * full.power);
        }
      }
    }
  }
}

TEST(SimFastPaths, StretchesOfRawFramesEqualOneGenerateCallPerStretch) {
  // The plant's batched camera call against one generate() per substep: bit for bit, for one and
  // several LEDs, flicker on (both shapes) and off, starts on and off the flicker's anchors and
  // slot edges, stretches of 1..23 samples; a bad pose anywhere writes nothing.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> y(-0.1, 0.1), z(-0.04, 0.04), a(-0.3, 0.3);
  for (const int leds : {1, 3}) {
    for (const double depth : {0.0, 0.3}) {
      for (const AmbientFlickerShape shape : {AmbientFlickerShape::rectified, AmbientFlickerShape::sine}) {
        PsdCameraOptions options = PsdCameraOptions::preset("paper");
        options.led_count = leds;
        options.ambient_flicker_depth = depth;
        options.ambient_flicker_shape = shape;
        const PsdCamera camera(options);
        for (int trial = 0; trial < 6; ++trial) {
          const std::size_t stretches = 1 + rng() % 12, per = 1 + rng() % 23;
          const std::int64_t first = static_cast<std::int64_t>(rng() % 5000);
          std::vector<LedPose> poses(stretches * static_cast<std::size_t>(leds));
          for (LedPose& pose : poses) pose = LedPose{{y(rng), z(rng)}, PsdCamera::led_axis(a(rng), a(rng))};
          std::vector<std::int16_t> batched(4 * stretches * per, -7), single(4 * stretches * per, -9);
          for (const std::size_t count : {std::size_t{0}, static_cast<std::size_t>(leds)}) {
            ASSERT_TRUE(camera.generate_stretches(poses.data(), count, stretches, per, first, batched.data()));
            for (std::size_t s = 0; s < stretches; ++s) {
              ASSERT_TRUE(camera.generate(poses.data() + s * static_cast<std::size_t>(leds), count,
                                          first + static_cast<std::int64_t>(s * per), per, single.data() + 4 * s * per));
            }
            ASSERT_EQ(batched, single) << "leds " << leds << " depth " << depth << " trial " << trial;
          }
          poses.back().position.x() = NAN;
          std::vector<std::int16_t> untouched(batched.size(), 5);
          EXPECT_FALSE(camera.generate_stretches(poses.data(), static_cast<std::size_t>(leds), stretches, per, first,
                                                 untouched.data()));
          EXPECT_EQ(untouched, std::vector<std::int16_t>(batched.size(), 5));
        }
      }
    }
  }
}

TEST(SimFastPaths, DriveAndForceFilterInlineStepsMatchTheirFormulasAndIgnoreBadSteps) {
  // Drive: the motor slews toward N * command within the limits and integrates by the trapezoid,
  // the joint follows through the play (eq. 1); the references here are written independently.
  DriveOptions o;
  o.gear_ratio = 66.0;
  o.max_motor_speed = 600.0;
  o.max_motor_acceleration = 2.0e4;
  o.deadband_plus = 0.03;
  o.deadband_minus = -0.02;
  Drive drive(o);
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> command(-12.0, 12.0);
  double speed = 0.0, motor = 0.0, joint = 0.0;
  const double dt = 1e-4;
  double wanted_rate = 0.0;
  for (int k = 0; k < 20000; ++k) {
    if (k % 300 == 0) wanted_rate = command(rng);
    drive.step(wanted_rate, dt);
    const double wanted = std::clamp(o.gear_ratio * wanted_rate, -o.max_motor_speed, o.max_motor_speed);
    const double next = speed + std::clamp(wanted - speed, -o.max_motor_acceleration * dt, o.max_motor_acceleration * dt);
    motor += 0.5 * (speed + next) * dt;
    speed = next;
    const double u = motor / o.gear_ratio;
    joint = std::clamp(joint, u - o.deadband_plus, u - o.deadband_minus);
    ASSERT_NEAR(drive.motor_angle(), motor, 1e-9) << k;
    ASSERT_NEAR(drive.joint_angle(), joint, 1e-10) << k;
    if (k % 977 == 0) {  // bad steps in between change nothing, before and after valid ones
      const double angle = drive.joint_angle(), motor_angle = drive.motor_angle();
      drive.step(wanted_rate, -dt);
      drive.step(wanted_rate, 0.0);
      drive.step(wanted_rate, NAN);
      ASSERT_EQ(drive.joint_angle(), angle);
      ASSERT_EQ(drive.motor_angle(), motor_angle);
    }
  }
  // The force filter: y += (1 - exp(-2 pi f dt)) (A^T F - y); a bad dt leaves it.
  ForceSensorOptions f;
  f.bandwidth = 150.0;
  ForceSensor sensor(f);
  for (const double bad : {-1.0, 0.0, static_cast<double>(NAN)}) {
    sensor.filter_with_axes(Eigen::Vector2d(1.0, 2.0), Eigen::Vector2d(1.0, 0.0), Eigen::Vector2d(0.0, 1.0), bad);
    EXPECT_EQ(sensor.filtered(), Eigen::Vector2d::Zero());
  }
  Eigen::Vector2d y = Eigen::Vector2d::Zero();
  const double alpha = 1.0 - std::exp(-2.0 * M_PI * f.bandwidth * dt);
  std::normal_distribution<double> force(0.0, 3.0);
  for (int k = 0; k < 2000; ++k) {
    const Eigen::Vector2d F(force(rng), force(rng));
    const double angle = 0.001 * k;
    const Eigen::Vector2d u(std::cos(angle), std::sin(angle)), v(-std::sin(angle), std::cos(angle));
    sensor.filter_with_axes(F, u, v, dt);
    y += alpha * (Eigen::Vector2d(u.dot(F), v.dot(F)) - y);
    ASSERT_NEAR((sensor.filtered() - y).norm(), 0.0, 1e-12) << k;
    if (k % 500 == 0) {
      const Eigen::Vector2d kept = sensor.filtered();
      sensor.filter_with_axes(F, u, v, -dt);
      ASSERT_EQ(sensor.filtered(), kept);
    }
  }
}

TEST(SimFastPaths, JointRatesRefuseExactlyTheIllConditionedJacobians) {
  // The conditioning test without square roots for clearly well-conditioned Jacobians: the
  // decision against the singular values of an SVD (independent) away from the threshold, and
  // the rates against a direct solve.
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> entry(-1.0, 1.0), exponent(-9.0, 0.0);
  std::size_t refused = 0, accepted = 0;
  for (int k = 0; k < 20000; ++k) {
    Eigen::Matrix2d j;
    j << entry(rng), entry(rng), entry(rng), entry(rng);
    // make some nearly singular: the second row close to a multiple of the first
    if (k % 2 == 0) j.row(1) = entry(rng) * j.row(0) + std::pow(10.0, exponent(rng)) * Eigen::RowVector2d(entry(rng), entry(rng));
    const Eigen::Vector2d velocity(entry(rng), entry(rng));
    const Eigen::JacobiSVD<Eigen::Matrix2d> svd(j);
    const double ratio = svd.singularValues()(1) / svd.singularValues()(0);
    const double c = 1e-6;
    Eigen::Vector2d rates(7.0, 7.0);
    const bool ok = joint_rates_from_jacobian(j, velocity, rates, c);
    if (ratio > 1.01 * c) {
      ASSERT_TRUE(ok) << k;
      ASSERT_LT((j * rates - velocity).norm(), 1e-6 * velocity.norm() / ratio + 1e-12) << k;
      ++accepted;
    } else if (ratio < 0.99 * c) {
      ASSERT_FALSE(ok) << k;
      ASSERT_EQ(rates, Eigen::Vector2d(7.0, 7.0));
      ++refused;
    }
  }
  EXPECT_GT(refused, 1000u);
  EXPECT_GT(accepted, 1000u);
}
