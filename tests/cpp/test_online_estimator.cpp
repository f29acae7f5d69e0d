// The online estimator against an independent synthetic truth: motor paths with reversals,
// joints through the public Backlash play operator (not the estimator's own), the LED through
// the Arm interface, PSD = LED + seeded noise scaled by intensity.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include <Eigen/LU>

#include "fusion/detail/pan_tilt_led.hpp"
#include "psdtrace/backlash.hpp"
#include "psdtrace/error.hpp"
#include "psdtrace/online_estimator.hpp"

namespace psdtrace {
namespace {

constexpr double kPi = 3.141592653589793;

PanTiltArmOptions arm_options() {
  PanTiltArmOptions o;
  o.link_length = 0.35;
  o.plane_x = 0.35;
  return o;
}

struct Truth {
  double pan_plus = 0.07, pan_minus = -0.07, tilt_plus = 0.02, tilt_minus = -0.015;
  double pan_gap = 0.07, tilt_gap = -0.015;  // initial gap positions (at an edge: the worst start)
};

struct Outcome {
  double rms = 0.0;         // tool-centre error over the judged ticks [m]
  double max_error = 0.0;   // [m]
  double nees = 0.0;        // mean of e^T C^-1 e over the judged ticks
  double trace_before_dropout = 0.0, trace_end_dropout = 0.0;
  double dropout_error = 0.0;  // largest error during the dropout [m]
  OnlineEstimate last;
};

// Drives an estimator with `options` over `seconds` of a truth; samples invalid in
// [dropout_start, dropout_end); every `outlier_every`-th sample is a 5 cm outlier (0 = none).
Outcome drive(const OnlineEstimatorOptions& options, const Truth& truth, double seconds, double noise, std::uint64_t seed,
          double judge_after = 2.0, double dropout_start = -1.0, double dropout_end = -1.0, int outlier_every = 0,
          int invalid_every = 0) {
  const PanTiltArm arm(arm_options());
  BacklashOptions pan, tilt;
  pan.deadband_plus = truth.pan_plus;
  pan.deadband_minus = truth.pan_minus;
  tilt.deadband_plus = truth.tilt_plus;
  tilt.deadband_minus = truth.tilt_minus;
  const double quantum = 2.0 * kPi / (512.0 * 66.0);
  std::array<Backlash, 2> play{{Backlash(pan), Backlash(tilt)}};
  const double m0[2] = {0.0, 0.5 * 0.09 * std::sin(0.5)};
  play[0].reset(0.0 - truth.pan_gap);
  play[1].reset(0.09 * std::sin(0.5) - truth.tilt_gap);
  (void)m0;
  OnlineEstimator estimator(arm_options(), options);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.5, 1.5);
  Outcome run;
  double sum = 0.0, nees = 0.0;
  long count = 0;
  const long n = static_cast<long>(seconds * 1000.0);
  for (long k = 0; k < n; ++k) {
    const double t = 0.001 * static_cast<double>(k);
    const double motor[2] = {0.2 * std::sin(2.0 * kPi * 0.13 * t) - 0.01 * t,
                             0.09 * std::sin(2.0 * kPi * 0.31 * t + 0.5)};
    Eigen::Vector2d encoder, joints;
    for (int j = 0; j < 2; ++j) {
      encoder[j] = std::floor(motor[j] / quantum) * quantum;
      joints[j] = play[j].step(motor[j]);
    }
    estimator.tick(t, encoder);
    // The PSD sample of this tick, its window centred half a tick earlier: the joints then.
    const double a = arm.tool_angle(joints);
    const Eigen::Vector2d led = arm.forward(joints) + Eigen::Vector2d(-std::sin(a) * 0.012, std::cos(a) * 0.012);
    const double intensity = uniform(rng);
    Eigen::Vector2d measured = led + (noise / intensity) * Eigen::Vector2d(normal(rng), normal(rng));
    bool valid = !(t >= dropout_start && t < dropout_end);
    if (invalid_every > 0 && k % invalid_every == 0) {
      valid = false;
      measured = Eigen::Vector2d(NAN, NAN);
    }
    if (outlier_every > 0 && k % outlier_every == 0) measured += Eigen::Vector2d(0.05, -0.03);
    estimator.update(t, measured, intensity, valid);
    OnlineEstimate e;
    estimator.estimate(e);
    const Eigen::Vector2d error = e.tool_centre - arm.forward(joints);
    if (t >= judge_after) {
      sum += error.squaredNorm();
      run.max_error = std::max(run.max_error, error.norm());
      nees += error.dot(e.tool_centre_covariance.inverse() * error);
      ++count;
    }
    if (dropout_start > 0.0 && std::abs(t - dropout_start) < 0.5e-3) run.trace_before_dropout = e.tool_centre_covariance.trace();
    if (dropout_start > 0.0 && std::abs(t - (dropout_end - 0.001)) < 0.5e-3) {
      run.trace_end_dropout = e.tool_centre_covariance.trace();
    }
    if (t >= dropout_start && t < dropout_end) run.dropout_error = std::max(run.dropout_error, error.norm());
    run.last = e;
  }
  run.rms = std::sqrt(sum / static_cast<double>(count));
  run.nees = nees / static_cast<double>(count);
  return run;
}

OnlineEstimatorOptions nominal(const Truth& truth, double scale = 1.0) {
  OnlineEstimatorOptions o;
  o.deadband_plus = {{truth.pan_plus * scale, truth.tilt_plus * scale}};
  o.deadband_minus = {{truth.pan_minus * scale, truth.tilt_minus * scale}};
  const double quantum = 2.0 * kPi / (512.0 * 66.0);
  o.encoder_quantum = {{quantum, quantum}};
  o.psd_noise = 2.0e-3;
  return o;
}

TEST(OnlineEstimator, UnknownInitialGapConvergesToTheTrueToolCentre) {
  const Truth truth;
  // The true gap starts at an edge, the estimator's prior at the gap's centre (24 mm of pan).
  // 0.1 mm RMS before gap_float_per_motion; the variance a moving joint now gains inside its
  // gap (robustness to a dynamic gap: AJointDraggedAlong... below) costs some of the 1 mm PSD
  // noise's averaging on this purely kinematic truth: 0.17 mm measured.
  const Outcome run = drive(nominal(truth), truth, 20.0, 1.0e-3, 1);
  EXPECT_LT(run.rms, 2.0e-4) << run.rms;
  EXPECT_LT(run.max_error, 1.0e-3);
  // Encoder-only error here is of the order of l * gap = 24 mm: the estimate is 200x better.
  EXPECT_EQ(run.last.status, OnlineStatus::tracking);
  EXPECT_GT(run.last.accepted, 15000);
  // The learned noise is the simulated one (1 mm at unit intensity; the mean intensity is 1).
  EXPECT_NEAR(run.last.psd_noise[0], 1.0e-3, 0.2e-3);
  EXPECT_NEAR(run.last.psd_noise[1], 1.0e-3, 0.2e-3);
}

TEST(OnlineEstimator, CovarianceIsConsistentWithTheError) {
  const Truth truth;
  double nees = 0.0;
  for (std::uint64_t seed : {2u, 3u, 4u}) nees += drive(nominal(truth), truth, 20.0, 1.0e-3, seed).nees / 3.0;
  // Two degrees of freedom: a consistent filter gives ~2; accept a factor of 3 either way.
  EXPECT_GT(nees, 2.0 / 3.0);
  EXPECT_LT(nees, 6.0);
}

TEST(OnlineEstimator, DropoutOfSecondsGrowsTheCovarianceAndStaysOnTheEncoders) {
  const Truth truth;
  const Outcome run = drive(nominal(truth), truth, 20.0, 1.0e-3, 5, 2.0, 10.0, 14.0);
  // The same run without the dropout (an empty window ending at the same time).
  const Outcome reference = drive(nominal(truth), truth, 20.0, 1.0e-3, 5, 2.0, 14.0, 14.0);
  EXPECT_GT(run.trace_end_dropout, 1.5 * reference.trace_end_dropout)
      << run.trace_end_dropout << " vs " << reference.trace_end_dropout;
  // Through 4 s without the PSD the encoders + the learned gaps keep the error small (the
  // deadbands were learned before): well under the 24 mm of the encoder path.
  EXPECT_LT(run.dropout_error, 1.0e-3) << run.dropout_error;
  EXPECT_LT(run.rms, 3.0e-4);
  EXPECT_EQ(run.last.status, OnlineStatus::tracking);
}

TEST(OnlineEstimator, StatusSaysDropoutWhileThePsdIsGone) {
  const Truth truth;
  OnlineEstimator estimator(arm_options(), nominal(truth));
  OnlineEstimate e;
  estimator.step(0.0, Eigen::Vector2d(0.0, 0.0), e);
  EXPECT_EQ(e.status, OnlineStatus::encoders_only);
  EXPECT_EQ(estimator.update(0.0, Eigen::Vector2d(0.0, 0.012), 1.0, true), OnlineUpdate::accepted);
  estimator.step(0.05, Eigen::Vector2d(0.0, 0.0), e);
  EXPECT_EQ(e.status, OnlineStatus::tracking);
  estimator.step(1.0, Eigen::Vector2d(0.0, 0.0), e);
  EXPECT_EQ(e.status, OnlineStatus::dropout);
}

TEST(OnlineEstimator, DeadbandsDifferentFromNominalAreAdaptedWithinTheBound) {
  const Truth truth;
  // The description says the gaps are 25 % smaller than they are.
  OnlineEstimatorOptions o = nominal(truth, 0.75);
  o.deadband_prior_std = 0.01;
  const Outcome adapted = drive(o, truth, 30.0, 1.0e-3, 6, 10.0, 20.0, 26.0);
  EXPECT_LT(adapted.rms, 3.0e-4) << adapted.rms;
  EXPECT_NEAR(adapted.last.deadband_plus[0], truth.pan_plus, 0.1 * (truth.pan_plus - truth.pan_minus));
  EXPECT_NEAR(adapted.last.deadband_minus[0], truth.pan_minus, 0.1 * (truth.pan_plus - truth.pan_minus));
  // Bounded: with a zero bound and a tight prior the deadbands cannot leave nominal +- prior std.
  o.deadband_bound = 0.0;
  o.deadband_prior_std = 1.0e-3;
  const Outcome bounded = drive(o, truth, 10.0, 1.0e-3, 6);
  EXPECT_LE(bounded.last.deadband_plus[0], 0.75 * truth.pan_plus + 1.0e-3 + 1e-12);
  EXPECT_GE(bounded.last.deadband_minus[0], 0.75 * truth.pan_minus - 1.0e-3 - 1e-12);
}

TEST(OnlineEstimator, InvalidSamplesAndOutliersAreSkipped) {
  const Truth truth;
  const Outcome clean = drive(nominal(truth), truth, 15.0, 1.0e-3, 7);
  const Outcome dirty = drive(nominal(truth), truth, 15.0, 1.0e-3, 7, 2.0, -1.0, -1.0, 37, 5);
  EXPECT_LT(dirty.rms, 1.5 * clean.rms + 2.0e-5);
  EXPECT_GT(dirty.last.rejected, 200);
  OnlineEstimator estimator(arm_options(), nominal(truth));
  EXPECT_EQ(estimator.update(0.0, Eigen::Vector2d(0.0, 0.0), 1.0, true), OnlineUpdate::not_started);
  estimator.tick(0.0, Eigen::Vector2d(0.0, 0.0));
  EXPECT_EQ(estimator.update(0.0, Eigen::Vector2d(NAN, 0.0), 1.0, true), OnlineUpdate::invalid);
  EXPECT_EQ(estimator.update(0.0, Eigen::Vector2d(0.0, 0.0), 0.0, true), OnlineUpdate::invalid);
  EXPECT_EQ(estimator.update(0.0, Eigen::Vector2d(0.0, 0.0), 1.0, false), OnlineUpdate::invalid);
  EXPECT_EQ(estimator.update(0.0, Eigen::Vector2d(0.0, 0.0), 1.0, true, 1), OnlineUpdate::other_led);
  estimator.tick(1.0, Eigen::Vector2d(0.0, 0.0));
  EXPECT_EQ(estimator.update(0.5, Eigen::Vector2d(0.0, 0.0), 1.0, true), OnlineUpdate::too_old);
  EXPECT_FALSE(estimator.tick(NAN, Eigen::Vector2d(0.0, 0.0)));
  EXPECT_FALSE(estimator.tick(2.0, Eigen::Vector2d(NAN, 0.0)));
}

TEST(OnlineEstimator, ClosedFormLedModelMatchesTheArm) {
  const PanTiltArm arm(arm_options());
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> angle(-0.8, 0.8);
  const Eigen::Vector2d offset(0.003, 0.012);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector2d q(angle(rng), angle(rng));
    detail::PanTiltPose pose;
    detail::pan_tilt_pose(arm, q, offset, pose);
    auto led_of = [&](const Eigen::Vector2d& joints) {
      const double a = arm.tool_angle(joints);
      return Eigen::Vector2d(arm.forward(joints) +
                             Eigen::Vector2d(std::cos(a) * offset.x() - std::sin(a) * offset.y(),
                                             std::sin(a) * offset.x() + std::cos(a) * offset.y()));
    };
    EXPECT_LT((pose.tool_centre - arm.forward(q)).norm(), 1e-15);
    EXPECT_LT((pose.tool_jacobian - arm.jacobian(q)).norm(), 1e-14);
    EXPECT_LT((pose.led - led_of(q)).norm(), 1e-15);
    for (int j = 0; j < 2; ++j) {
      Eigen::Vector2d a = q, b = q;
      a[j] += 1e-6;
      b[j] -= 1e-6;
      const Eigen::Vector2d numeric = (led_of(a) - led_of(b)) / 2e-6;
      EXPECT_LT((pose.led_jacobian.col(j) - numeric).norm(), 1e-8);
    }
  }
}

TEST(OnlineEstimator, BatchEqualsTheTickByTickEstimator) {
  const Truth truth;
  const OnlineEstimatorOptions o = nominal(truth);
  const int n = 3000;
  Eigen::VectorXd t(n), intensity = Eigen::VectorXd::Ones(n);
  RowMatrixX2d encoder(n, 2), led(n, 2);
  Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1> valid = Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1>::Ones(n);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal(0.0, 1e-3);
  for (int k = 0; k < n; ++k) {
    t[k] = 1e-3 * k;
    encoder.row(k) << 0.1 * std::sin(t[k]), 0.05 * std::cos(2 * t[k]);
    led.row(k) << 0.35 * std::sin(encoder(k, 0)) + normal(rng), 0.012 + 0.35 * std::sin(encoder(k, 1)) + normal(rng);
  }
  const OnlineTrack track = run_online_estimator(arm_options(), o, t, encoder, t, led, intensity, valid, Eigen::VectorXi());
  OnlineEstimator estimator(arm_options(), o);
  OnlineEstimate e;
  for (int k = 0; k < n; ++k) {
    estimator.tick(t[k], encoder.row(k).transpose());
    estimator.update(t[k], led.row(k).transpose(), 1.0, true);
    estimator.estimate(e);
    ASSERT_EQ(track.tool_centre(k, 0), e.tool_centre[0]);
    ASSERT_EQ(track.tool_centre(k, 1), e.tool_centre[1]);
    ASSERT_EQ(track.tool_centre_covariance(k, 3), e.tool_centre_covariance(1, 1));
  }
  Eigen::VectorXd unordered = t;
  unordered[5] = -1.0;
  EXPECT_THROW(run_online_estimator(arm_options(), o, unordered, encoder, t, led, intensity, valid, Eigen::VectorXi()),
               InvalidArgument);
  EXPECT_THROW(run_online_estimator(arm_options(), o, t, encoder.topRows(5), t, led, intensity, valid, Eigen::VectorXi()),
               InvalidArgument);
}

TEST(OnlineEstimator, BadOptionsNameTheField) {
  OnlineEstimatorOptions o;
  o.deadband_plus = {{-0.1, 0.0}};
  o.deadband_minus = {{0.0, 0.0}};
  try {
    OnlineEstimator estimator(arm_options(), o);
    FAIL();
  } catch (const InvalidArgument& error) {
    EXPECT_NE(std::string(error.what()).find("deadband_plus[0]"), std::string::npos) << error.what();
  }
  o = OnlineEstimatorOptions();
  o.psd_noise = 0.0;
  EXPECT_THROW(OnlineEstimator(arm_options(), o), InvalidArgument);
  o = OnlineEstimatorOptions();
  o.outlier_gate = NAN;
  EXPECT_THROW(OnlineEstimator(arm_options(), o), InvalidArgument);
  o = OnlineEstimatorOptions();
  o.noise_intensity_exponent = 3.0;
  EXPECT_THROW(OnlineEstimator(arm_options(), o), InvalidArgument);
}

}  // namespace
}  // namespace psdtrace

namespace psdtrace {
namespace {

// A joint dragged along on one edge of its gap (a dynamic gap: the contact torque holds it
// there whichever way the motor turns), which the play operator would pin on the other edge
// whenever the motor moves up: the gap variance a moving joint gains (gap_float_per_motion)
// lets the PSD hold the estimate on the truth; without it the estimate follows the model.
double dragged_joint_rms(double float_per_motion) {
  const PanTiltArm arm(arm_options());
  OnlineEstimatorOptions options;
  options.deadband_plus = {{0.02, 0.01}};
  options.deadband_minus = {{-0.02, -0.01}};
  const double quantum = 2.0 * kPi / (512.0 * 66.0);
  options.encoder_quantum = {{quantum, quantum}};
  options.gap_float_per_motion = float_per_motion;
  OnlineEstimator estimator(arm_options(), options);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal(0.0, 2e-4);
  double sum = 0.0;
  long count = 0;
  OnlineEstimate estimate;
  for (long k = 0; k < 20000; ++k) {
    const double t = 0.001 * static_cast<double>(k);
    const Eigen::Vector2d motor(0.15 * std::sin(2.0 * kPi * 0.2 * t), 0.05 * std::sin(2.0 * kPi * 0.3 * t));
    Eigen::Vector2d encoder;
    for (int j = 0; j < 2; ++j) encoder[j] = std::floor(motor[j] / quantum) * quantum;
    const Eigen::Vector2d joints = encoder - Eigen::Vector2d(-0.02, -0.01);  // on d_minus all the time
    estimator.tick(t, encoder);
    const double a = arm.tool_angle(joints);
    const Eigen::Vector2d led = arm.forward(joints) + Eigen::Vector2d(-std::sin(a) * 0.012, std::cos(a) * 0.012);
    estimator.update(t, led + Eigen::Vector2d(normal(rng), normal(rng)), 1.0, true);
    estimator.estimate(estimate);
    if (t > 2.0) {
      sum += (estimate.tool_centre - arm.forward(joints)).squaredNorm();
      ++count;
    }
  }
  return std::sqrt(sum / static_cast<double>(count));
}

TEST(OnlineEstimator, AJointDraggedAlongOnOneEdgeIsTrackedWhenItsGapMayFloatWithTheMotion) {
  const double rigid = dragged_joint_rms(0.0);
  const double floating = dragged_joint_rms(OnlineEstimatorOptions{}.gap_float_per_motion);
  std::printf("dragged joint: tool-centre RMS %.3f mm without float, %.3f mm with (default)\n", 1e3 * rigid,
              1e3 * floating);
  EXPECT_GT(OnlineEstimatorOptions{}.gap_float_per_motion, 0.0);
  EXPECT_LT(floating, 0.5 * rigid);
  EXPECT_LT(floating, 0.3e-3);
  OnlineEstimatorOptions bad;
  bad.gap_float_per_motion = -1.0;
  EXPECT_THROW(OnlineEstimator(arm_options(), bad), InvalidArgument);
}

}  // namespace
}  // namespace psdtrace
