#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "psdtrace/error.hpp"
#include "psdtrace/sim/psd_camera.hpp"

using psdtrace::LedPose;
using psdtrace::PsdCamera;
using psdtrace::PsdCameraOptions;

TEST(SimPsdCamera, ProjectionRoundTripAndInversion) {
  PsdCameraOptions options;
  options.optical_axis_y = 0.01;
  options.optical_axis_z = -0.02;
  const PsdCamera camera(options);
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> ys(-0.12, 0.12), zs(-0.05, 0.05);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector2d p(ys(rng), zs(rng));
    const Eigen::Vector2d uv = camera.project(p);
    EXPECT_NEAR(uv.x(), -0.016 * (p.x() - 0.01) / 0.5, 1e-15);  // inverted image
    EXPECT_NEAR(uv.y(), -0.016 * (p.y() + 0.02) / 0.5, 1e-15);
    EXPECT_NEAR((camera.ideal_inverse_projection(uv) - p).norm(), 0.0, 1e-15);
  }
}

TEST(SimPsdCamera, IdealCurrentsGiveTheSpotBack) {
  for (auto formula : {psdtrace::PsdFormula::duo_lateral, psdtrace::PsdFormula::tetra_lateral,
                       psdtrace::PsdFormula::pin_cushion}) {
    PsdCameraOptions options;
    options.formula = formula;
    options.nonlinearity_scale = 0.0;
    const PsdCamera camera(options);
    std::mt19937_64 rng(2);
    std::uniform_real_distribution<double> where(-0.0025, 0.0025);
    for (int i = 0; i < 200; ++i) {
      const double u = where(rng), v = where(rng);  // |a| + |b| < 1 (tetra-lateral range)
      std::array<double, 4> currents{};
      ASSERT_TRUE(camera.electrode_currents(u, v, 1e-6, currents));
      double total = currents[0] + currents[1] + currents[2] + currents[3];
      EXPECT_NEAR(total, formula == psdtrace::PsdFormula::duo_lateral ? 2e-6 : 1e-6, 1e-18);
      double got_u = 0, got_v = 0;
      ASSERT_TRUE(psdtrace::position_from_currents(currents, 0.012, 0.012, formula, got_u, got_v));
      EXPECT_NEAR(got_u, u, 1e-15);
      EXPECT_NEAR(got_v, v, 1e-15);
    }
  }
}

TEST(SimPsdCamera, NonlinearityIsMildForDuoLateralStrongerOtherwise) {
  auto error_at_corner = [](psdtrace::PsdFormula formula) {
    PsdCameraOptions options;
    options.formula = formula;
    const PsdCamera camera(options);
    std::array<double, 4> currents{};
    camera.electrode_currents(0.0024, 0.0024, 1e-6, currents);
    double u = 0, v = 0;
    psdtrace::position_from_currents(currents, 0.012, 0.012, formula, u, v);
    return std::hypot(u - 0.0024, v - 0.0024);
  };
  const double duo = error_at_corner(psdtrace::PsdFormula::duo_lateral);
  EXPECT_GT(duo, 0.0);
  EXPECT_LT(duo, 50e-6);
  EXPECT_GT(error_at_corner(psdtrace::PsdFormula::tetra_lateral), 3 * duo);
  EXPECT_GT(error_at_corner(psdtrace::PsdFormula::pin_cushion), 2 * duo);
}

TEST(SimPsdCamera, SameSeedSameSamplesForAnySplit) {
  PsdCameraOptions options = PsdCameraOptions::preset("paper");
  options.led_count = 2;
  const PsdCamera camera(options);
  const LedPose leds[2] = {{{0.02, 0.01}, {1, 0, 0}}, {{-0.03, 0.0}, PsdCamera::led_axis(0.1, 0.0)}};
  std::vector<std::int16_t> whole(4 * 1000), parts(4 * 1000);
  ASSERT_TRUE(camera.generate(leds, 2, 500, 1000, whole.data()));
  ASSERT_TRUE(camera.generate(leds, 2, 500, 333, parts.data()));
  ASSERT_TRUE(camera.generate(leds, 2, 833, 667, parts.data() + 4 * 333));
  EXPECT_EQ(whole, parts);
  options.seed = 2;
  const PsdCamera other(options);
  std::vector<std::int16_t> reseeded(4 * 1000);
  ASSERT_TRUE(other.generate(leds, 2, 500, 1000, reseeded.data()));
  EXPECT_NE(whole, reseeded);
  EXPECT_FALSE(camera.generate(leds, 1, 0, 10, whole.data()));  // wrong LED count
  EXPECT_FALSE(camera.generate(leds, 2, -1, 10, whole.data()));
}

TEST(SimPsdCamera, NoiseFreeSamplesFollowTheModel) {
  PsdCameraOptions options;
  options.shot_noise = false;
  options.current_noise_density = 0.0;
  options.ambient_current = 0.0;
  options.dark_current = 0.0;
  options.nonlinearity_scale = 0.0;
  const PsdCamera camera(options);
  const LedPose led{{0.03, -0.01}, {1, 0, 0}};
  const psdtrace::PsdSpot spot = camera.spot(led);
  // Independent radiometry: I0 cos^n(psi) A cos(theta) / r^2 * T * R; psi = theta here.
  const double r = std::sqrt(0.25 + 0.03 * 0.03 + 0.01 * 0.01);
  const double c = 0.5 / r;
  const double area = M_PI / 4 * 0.0057 * 0.0057;
  const double expected = 0.42 * 0.8 * 0.01 * std::pow(c, 10) * area * c / (r * r);
  EXPECT_NEAR(spot.photocurrent, expected, 1e-12 * expected);
  std::vector<std::int16_t> frames(4 * 100);
  ASSERT_TRUE(camera.generate(&led, 1, 0, 100, frames.data()));
  const double counts_per_ampere = 1e6 * 32768 / 2.5;
  const double u = -0.016 * 0.03 / 0.5, a = 2 * u / 0.012;
  for (int n = 0; n < 100; ++n) {
    const bool on = std::cos(2 * M_PI * 1e4 * n / 1e5) >= -1e-12;
    const double i1 = on ? expected * (1 + a) / 2 : 0.0;
    EXPECT_EQ(frames[4 * n], static_cast<std::int16_t>(std::nearbyint(i1 * counts_per_ampere))) << n;
  }
}

TEST(SimPsdCamera, ChainOptionsMatchTheCamera) {
  PsdCameraOptions options = PsdCameraOptions::preset("typical");
  options.led_count = 3;
  options.samples_per_slot = 250;
  options.settle_samples = 10;
  options.modulation_phase = 0.7;
  const PsdCamera camera(options);
  const psdtrace::PsdChainOptions chain = camera.chain_options();
  EXPECT_EQ(chain.sample_rate, options.sample_rate);
  EXPECT_EQ(chain.modulation_frequency, options.modulation_frequency);
  EXPECT_EQ(chain.reference_phase, 0.7);
  EXPECT_EQ(chain.led_count, 3);
  EXPECT_EQ(chain.samples_per_slot, 250);
  EXPECT_EQ(chain.settle_samples, 10);
  EXPECT_EQ(chain.active_length_u, 0.012);
  EXPECT_EQ(chain.adc_full_scale, 32767.0);
  EXPECT_NEAR(chain.channel_gain[0], 2.5 / 32768 / 1e6, 1e-20);
  EXPECT_NEAR(chain.dark_offset[2], 1e-9 * 1e6 * 32768 / 2.5, 1e-9);
}

TEST(SimPsdCamera, PresetsAndBadOptions) {
  EXPECT_NO_THROW(PsdCamera(PsdCameraOptions::preset("paper")));
  EXPECT_NO_THROW(PsdCamera(PsdCameraOptions::preset("typical")));
  EXPECT_THROW(PsdCameraOptions::preset("nope"), psdtrace::InvalidArgument);
  PsdCameraOptions options;
  options.modulation_frequency = 6e4;  // above Nyquist at 100 kS/s
  try {
    PsdCamera{options};
    FAIL();
  } catch (const psdtrace::InvalidArgument& error) {
    EXPECT_NE(std::string(error.what()).find("modulation_frequency"), std::string::npos);
  }
  options = PsdCameraOptions();
  options.adc_bits = 17;
  EXPECT_THROW(PsdCamera{options}, psdtrace::InvalidArgument);
  options = PsdCameraOptions();
  options.settle_samples = options.samples_per_slot;
  EXPECT_THROW(PsdCamera{options}, psdtrace::InvalidArgument);
}

namespace {
// Mean and standard deviation of the chain's (y, z) = ideal inverse projection of (u, v).
struct PlaneStats {
  Eigen::Vector2d mean{0, 0}, std{0, 0};
  std::size_t count = 0;
};

PlaneStats run_chain(const PsdCamera& camera, const LedPose& led, int slots) {
  psdtrace::PsdChain chain(camera.chain_options());
  const std::size_t samples = static_cast<std::size_t>(slots) * camera.options().samples_per_slot;
  std::vector<std::int16_t> frames(4 * samples);
  EXPECT_TRUE(camera.generate(&led, 1, 0, samples, frames.data()));
  psdtrace::PsdSamples out;
  chain.process(frames.data(), samples, out);
  PlaneStats stats;
  Eigen::Vector2d sum(0, 0), sum2(0, 0);
  for (std::size_t k = 0; k < out.size(); ++k) {
    EXPECT_EQ(out.valid[k], 1);
    const Eigen::Vector2d p = camera.ideal_inverse_projection(Eigen::Vector2d(out.u[k], out.v[k]));
    sum += p;
    sum2 += p.cwiseProduct(p);
  }
  stats.count = out.size();
  stats.mean = sum / double(stats.count);
  stats.std = (sum2 / double(stats.count) - stats.mean.cwiseProduct(stats.mean)).cwiseSqrt();
  return stats;
}
}  // namespace

TEST(SimPsdCamera, ChainGivesTheLedBackWithinThePredictedNoise) {
  PsdCameraOptions options = PsdCameraOptions::preset("typical");
  options.nonlinearity_scale = 0.0;
  options.distortion_k1 = 0.0;
  options.ambient_current = 1e-6;  // 3x the LED: rejected by the lock-in
  const PsdCamera camera(options);
  const LedPose led{{-0.07, 0.03}, {1, 0, 0}};
  const int slots = 1000;
  const PlaneStats stats = run_chain(camera, led, slots);
  ASSERT_EQ(stats.count, static_cast<std::size_t>(slots));
  const psdtrace::PsdNoiseEstimate predicted = camera.expected_position_noise(led, camera.chain_options());
  EXPECT_NEAR(stats.mean.x(), -0.07, 4 * predicted.sigma_y / std::sqrt(slots));
  EXPECT_NEAR(stats.mean.y(), 0.03, 4 * predicted.sigma_z / std::sqrt(slots));
  EXPECT_NEAR(stats.std.x() / predicted.sigma_y, 1.0, 0.12);
  EXPECT_NEAR(stats.std.y() / predicted.sigma_z, 1.0, 0.12);
}

TEST(SimPsdCamera, UnmodulatedAmbientBiasesThePosition) {
  PsdCameraOptions options = PsdCameraOptions::preset("typical");
  options.nonlinearity_scale = 0.0;
  options.distortion_k1 = 0.0;
  options.modulation_frequency = 0.0;
  options.ambient_flicker_depth = 0.0;
  options.ambient_current = 1e-6;
  const PsdCamera camera(options);
  const LedPose led{{-0.07, 0.03}, {1, 0, 0}};
  const PlaneStats stats = run_chain(camera, led, 200);
  // Centred ambient light pulls a duo-lateral reading towards the centre by I_led / (I_led + I_amb).
  const double share = camera.spot(led).photocurrent / (camera.spot(led).photocurrent + 1e-6);
  EXPECT_NEAR(stats.mean.x(), -0.07 * share, 2e-4);
  EXPECT_NEAR(stats.mean.y(), 0.03 * share, 2e-4);
  EXPECT_GT(std::abs(stats.mean.x() + 0.07), 0.03);
}

TEST(SimPsdCamera, NoiseModelMatchesTheDirectPrediction) {
  const PsdCamera camera(PsdCameraOptions::preset("paper"));
  for (auto reference : {psdtrace::PsdReference::square, psdtrace::PsdReference::sine}) {
    psdtrace::PsdChainOptions chain = camera.chain_options();
    chain.reference = reference;
    const psdtrace::PsdNoiseModel model(camera, chain);
    for (const LedPose& led : {LedPose{{0.0, 0.0}, {1, 0, 0}}, LedPose{{0.1, -0.04}, PsdCamera::led_axis(0.2, 0.1)}}) {
      const auto a = model.estimate(led), b = camera.expected_position_noise(led, chain);
      EXPECT_DOUBLE_EQ(a.sigma_y, b.sigma_y);
      EXPECT_DOUBLE_EQ(a.sigma_z, b.sigma_z);
      EXPECT_GT(a.sigma_y, 1e-4);
      for (int c = 0; c < 4; ++c) EXPECT_GT(a.amplitude[c], 3 * a.amplitude_sigma[c]);
    }
  }
  psdtrace::PsdChainOptions bad = camera.chain_options();
  bad.samples_per_slot = 95;
  EXPECT_THROW(psdtrace::PsdNoiseModel(camera, bad), psdtrace::InvalidArgument);
}
