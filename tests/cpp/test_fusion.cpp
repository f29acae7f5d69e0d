#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "psdtrace/backlash.hpp"
#include "psdtrace/error.hpp"
#include "psdtrace/fusion.hpp"

namespace psdtrace {
namespace {

constexpr double kPi = 3.141592653589793;

struct Synthetic {
  Eigen::VectorXd time;
  RowMatrixX2d encoder, joints, tool_centre, led;
  Eigen::VectorXd weight;
  Eigen::Vector2d quantum;
};

// Encoder paths with reversals, joints through known backlash (independent: the public Backlash),
// LED through the arm, PSD = LED + offset + noise.
Synthetic make(const PanTiltArm& arm, const std::array<BacklashOptions, 2>& gaps, const Eigen::Vector2d& offset,
               double noise, double seconds, std::uint64_t seed) {
  Synthetic s;
  const Eigen::Index n = static_cast<Eigen::Index>(seconds * 1000.0);
  s.time.resize(n);
  s.encoder.resize(n, 2);
  s.joints.resize(n, 2);
  s.tool_centre.resize(n, 2);
  s.led.resize(n, 2);
  s.weight = Eigen::VectorXd::Ones(n);
  s.quantum = Eigen::Vector2d::Constant(2.0 * kPi / (512.0 * 66.0));
  std::array<Backlash, 2> play{{Backlash(gaps[0]), Backlash(gaps[1])}};
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, noise);
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t = 0.001 * static_cast<double>(k + 1);
    s.time[k] = t;
    const double motor[2] = {0.25 * std::sin(2.0 * kPi * 0.11 * t) - 0.04 * t / seconds,
                             0.09 * std::sin(2.0 * kPi * 0.37 * t + 0.5)};
    for (int j = 0; j < 2; ++j) {
      s.encoder(k, j) = std::floor(motor[j] / s.quantum[j]) * s.quantum[j];
      s.joints(k, j) = play[j].step(motor[j]);
    }
    const Eigen::Vector2d q = s.joints.row(k).transpose();
    s.tool_centre.row(k) = arm.forward(q).transpose();
    const double a = arm.tool_angle(q);
    const Eigen::Vector2d led_offset(0.0, 0.012);
    const Eigen::Vector2d rotated(std::cos(a) * led_offset.x() - std::sin(a) * led_offset.y(),
                                  std::sin(a) * led_offset.x() + std::cos(a) * led_offset.y());
    s.led.row(k) = (arm.forward(q) + rotated + offset + Eigen::Vector2d(normal(rng), normal(rng))).transpose();
  }
  return s;
}

PanTiltArmOptions paper_arm() {
  PanTiltArmOptions o;
  o.link_length = 0.35;
  o.plane_x = 0.35;
  return o;
}

double rms(const RowMatrixX2d& a, const RowMatrixX2d& b) {
  return std::sqrt((a - b).rowwise().squaredNorm().mean());
}

TEST(Fusion, IdentifiesKnownBacklashAndBeatsBothSources) {
  const PanTiltArm arm(paper_arm());
  BacklashOptions pan, tilt;
  pan.deadband_plus = 0.05;
  pan.deadband_minus = -0.06;
  pan.initial_output = -0.02;  // initial gap 0.02 (encoder starts at 0)
  tilt.deadband_plus = 0.010;
  tilt.deadband_minus = -0.008;
  tilt.initial_output = 0.0;
  const Eigen::Vector2d offset(3.0e-4, -2.0e-4);
  const double noise = 5.0e-4;
  const Synthetic s = make(arm, {pan, tilt}, offset, noise, 30.0, 7);

  FusionOptions options;
  options.fit_frame_offset = true;
  Fusion fusion(arm, options);
  const FusionResult r = fusion.run(s.time, s.encoder, s.quantum, s.time, s.led, s.weight);
  ASSERT_EQ(r.source, FusionSource::fused) << r.reason;
  const std::array<BacklashOptions, 2> truth{{pan, tilt}};
  for (int j = 0; j < 2; ++j) {
    EXPECT_NEAR(r.backlash[j].deadband_plus, truth[j].deadband_plus, 0.1 * std::abs(truth[j].deadband_plus)) << j;
    EXPECT_NEAR(r.backlash[j].deadband_minus, truth[j].deadband_minus, 0.1 * std::abs(truth[j].deadband_minus)) << j;
    EXPECT_TRUE(r.backlash[j].plus_observed && r.backlash[j].minus_observed);
    EXPECT_GE(r.backlash[j].reversals, 4);
  }
  EXPECT_NEAR(r.backlash[0].initial_gap, 0.02, 0.002);
  EXPECT_NEAR(r.frame_offset.x(), offset.x(), 2.0e-4);
  EXPECT_NEAR(r.frame_offset.y(), offset.y(), 2.0e-4);
  // The noise estimate comes from the data alone.
  EXPECT_NEAR(r.psd_noise.x(), noise, 0.1 * noise);
  EXPECT_NEAR(r.psd_noise.y(), noise, 0.1 * noise);

  RowMatrixX2d encoder_path(s.time.size(), 2);
  forward_batch(arm, s.encoder, encoder_path);
  RowMatrixX2d psd_path = s.led;
  psd_path.col(1).array() -= 0.012;  // near the centre the LED sits 12 mm above the tool centre
  // The fused path is in the PSD's frame (the absolute reference): the truth there.
  RowMatrixX2d truth_psd = s.tool_centre;
  truth_psd.rowwise() += offset.transpose();
  const double fused = rms(r.tool_centre, truth_psd);

  EXPECT_LT(fused, rms(encoder_path, s.tool_centre));
  EXPECT_LT(fused, rms(psd_path, s.tool_centre));
  EXPECT_LT(fused, 0.2 * noise);
}

// A shift of the PSD path the play model cannot explain (a joint thrown across a dynamic gap
// and back): `amplitude` [m] along y and z, ramped in over `ramp` [s] at t_on and out at t_off.
double thrown(double t, double t_on, double t_off, double ramp, double amplitude) {
  const double in = std::clamp((t - t_on) / ramp, 0.0, 1.0), out = std::clamp((t - t_off) / ramp, 0.0, 1.0);
  return amplitude * (in - out);
}

// The variance-adaptive residual walk follows a fast shift the global walk rate lags (the
// error around the two ramps drops) and costs next to nothing where the model holds.
TEST(Fusion, TheResidualWalkRateRisesLocallyWhereTheResidualMovesFast) {
  const PanTiltArm arm(paper_arm());
  BacklashOptions pan, tilt;
  pan.deadband_plus = 0.05;
  pan.deadband_minus = -0.06;
  tilt.deadband_plus = 0.010;
  tilt.deadband_minus = -0.008;
  const double noise = 2.5e-3, amplitude = 3.0e-3, ramp = 0.1, t_on = 8.0, t_off = 12.0;
  const Synthetic plain = make(arm, {pan, tilt}, Eigen::Vector2d::Zero(), noise, 20.0, 11);
  Synthetic s = plain;
  RowMatrixX2d truth = s.tool_centre;  // the PSD's frame: the shift is the truth there
  for (Eigen::Index k = 0; k < s.time.size(); ++k) {
    const double d = thrown(s.time[k], t_on, t_off, ramp, amplitude);
    s.led.row(k).array() += d;
    truth.row(k).array() += d;
  }
  FusionOptions fixed;
  fixed.walk_adapt_max = 1.0;  // the global rate only
  const FusionResult adaptive_run = Fusion(arm, FusionOptions{}).run(s.time, s.encoder, s.quantum, s.time, s.led, s.weight);
  const FusionResult fixed_run = Fusion(arm, fixed).run(s.time, s.encoder, s.quantum, s.time, s.led, s.weight);
  ASSERT_EQ(adaptive_run.source, FusionSource::fused) << adaptive_run.reason;
  ASSERT_EQ(fixed_run.source, FusionSource::fused) << fixed_run.reason;
  // The error near the ramps (0.5 s either side) and elsewhere.
  double near_adaptive = 0.0, near_fixed = 0.0, far_adaptive = 0.0, far_fixed = 0.0;
  int near = 0, far = 0;
  for (Eigen::Index k = 0; k < s.time.size(); ++k) {
    const double t = s.time[k];
    const bool at_ramp = std::abs(t - t_on - 0.5 * ramp) < 0.5 || std::abs(t - t_off - 0.5 * ramp) < 0.5;
    const double ea = (adaptive_run.tool_centre.row(k) - truth.row(k)).squaredNorm();
    const double ef = (fixed_run.tool_centre.row(k) - truth.row(k)).squaredNorm();
    (at_ramp ? near_adaptive : far_adaptive) += ea;
    (at_ramp ? near_fixed : far_fixed) += ef;
    (at_ramp ? near : far) += 1;
  }
  near_adaptive = std::sqrt(near_adaptive / near);
  near_fixed = std::sqrt(near_fixed / near);
  far_adaptive = std::sqrt(far_adaptive / far);
  far_fixed = std::sqrt(far_fixed / far);
  std::printf("near the ramps: adaptive %.3f mm, fixed %.3f mm; elsewhere %.3f / %.3f mm\n", 1e3 * near_adaptive,
              1e3 * near_fixed, 1e3 * far_adaptive, 1e3 * far_fixed);
  EXPECT_LT(near_adaptive, 0.7 * near_fixed);
  EXPECT_LT(far_adaptive, 1.1 * far_fixed);
  // Without a shift the adaptation stays (almost) off: the path is the fixed rate's.
  const FusionResult plain_adaptive =
      Fusion(arm, FusionOptions{}).run(plain.time, plain.encoder, plain.quantum, plain.time, plain.led, plain.weight);
  const FusionResult plain_fixed = Fusion(arm, fixed).run(plain.time, plain.encoder, plain.quantum, plain.time, plain.led, plain.weight);
  const double rms_adaptive = rms(plain_adaptive.tool_centre, plain.tool_centre);
  const double rms_fixed = rms(plain_fixed.tool_centre, plain.tool_centre);
  std::printf("no shift: adaptive %.4f mm, fixed %.4f mm\n", 1e3 * rms_adaptive, 1e3 * rms_fixed);
  EXPECT_LT(rms_adaptive, 1.05 * rms_fixed);
}

TEST(Fusion, PsdInvalidMostOfTheTimeFallsBackToTheEncoder) {
  const PanTiltArm arm(paper_arm());
  BacklashOptions pan, tilt;
  pan.deadband_plus = 0.05;
  pan.deadband_minus = -0.05;
  Synthetic s = make(arm, {pan, tilt}, Eigen::Vector2d::Zero(), 5.0e-4, 5.0, 3);
  for (Eigen::Index k = 0; k < s.weight.size(); ++k) s.weight[k] = (k % 10 == 0) ? 1.0 : 0.0;
  Fusion fusion(arm, FusionOptions{});
  const FusionResult r = fusion.run(s.time, s.encoder, s.quantum, s.time, s.led, s.weight);
  EXPECT_EQ(r.source, FusionSource::encoder);
  EXPECT_NE(r.reason.find("PSD is valid in only"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("using the encoder path"), std::string::npos) << r.reason;
  RowMatrixX2d encoder_path(s.time.size(), 2);
  forward_batch(arm, s.encoder, encoder_path);
  EXPECT_EQ((r.tool_centre - encoder_path).cwiseAbs().maxCoeff(), 0.0);
}

TEST(Fusion, BadOptionsAndInputsNameTheField) {
  const PanTiltArm arm(paper_arm());
  FusionOptions o;
  o.bin_duration = 0.0;
  try {
    Fusion f(arm, o);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("bin_duration"), std::string::npos);
  }
  for (const double bad : {0.5, std::nan("")}) {
    FusionOptions adapt;
    adapt.walk_adapt_max = bad;
    EXPECT_THROW(Fusion(arm, adapt), InvalidArgument) << bad;
  }
  {
    FusionOptions adapt;
    adapt.walk_adapt_margin = -1.0;
    try {
      Fusion f(arm, adapt);
      FAIL();
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find("walk_adapt_margin"), std::string::npos);
    }
  }
  Fusion fusion(arm, FusionOptions{});
  Eigen::VectorXd t(3);
  t << 0.0, 2.0, 1.0;
  RowMatrixX2d e = RowMatrixX2d::Zero(3, 2);
  EXPECT_THROW(fusion.run(t, e, Eigen::Vector2d::Zero(), t, e, Eigen::VectorXd::Ones(3)), InvalidArgument);
}

}  // namespace
}  // namespace psdtrace
