// The simulator's per-substep shortcuts (issue 18) against the plain computations they replace:
// the joints' sin/cos carried by rotation, the in-place contact, the LED rotation without
// atan2, the spot without its apparent position, the whole-order Lambertian pattern.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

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
