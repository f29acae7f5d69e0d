// Issue 14: with the estimate as the position reference, the start position and the soft
// limits are judged on the estimate, not on the encoders (control Controller, PositionSource
// hook), both through a stand-in source (an estimate a known distance off the encoders) and
// through the real online estimator (whose first estimate sits at the nominal gap centre).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "psdtrace/control.hpp"
#include "psdtrace/sim/plant.hpp"

using namespace psdtrace;

namespace {

ControllerOptions paper_options(double start_y) {
  const PlantOptions plant = PlantOptions::preset("paper");
  return nominal_controller_options(plant, FollowerOptions{}, start_y, 120.0);
}

Measurement at_joints(const ControllerOptions& o, double time, const Eigen::Vector2d& q) {
  const double counts_per_rad = o.joints[1].encoder_counts_per_revolution * o.joints[1].gear_ratio / (2 * M_PI);
  Measurement m;
  m.time = time;
  m.joint_count = 3;
  m.encoder_counts = {0, std::llround(q[0] * counts_per_rad), std::llround(q[1] * counts_per_rad)};
  return m;
}

//! The encoder tip shifted by `shift`; `use` false = fall back to the encoders.
class ShiftedSource final : public PositionSource {
 public:
  ShiftedSource(const Eigen::Vector2d& shift, bool use) : shift_(shift), use_(use) {}
  bool estimate(const Measurement&, const Command& command, const PsdSamples&, Eigen::Vector2d& tool_centre) noexcept
      override {
    tool_centre = command.encoder_tool_centre + shift_;
    return use_;
  }

 private:
  Eigen::Vector2d shift_;
  bool use_;
};

}  // namespace

TEST(PositionReference, TheSoftLimitsAreJudgedOnTheEstimate) {
  ControllerOptions o = paper_options(0.0);
  o.run.start_tolerance = std::numeric_limits<double>::infinity();
  o.limits.y_max = 0.05;
  const PanTiltArm arm(o.pan_tilt);
  Eigen::Vector2d q;
  ASSERT_TRUE(arm.inverse(Eigen::Vector2d(0.04, 0.0), q));  // the encoders: 10 mm inside y_max
  for (bool use : {true, false}) {
    Controller controller(o);
    ShiftedSource source(Eigen::Vector2d(0.02, 0.0), use);  // the estimate: 10 mm beyond it
    controller.set_position_source(&source);
    Command c;
    controller.step(at_joints(o, 0.0, q), c);
    if (use) {
      EXPECT_EQ(c.stop, ControlStop::position_limit);
      EXPECT_NEAR(c.estimate[0], 0.06, 1e-4);
      EXPECT_NE(std::string(controller.stop_message()).find("limits.y_max"), std::string::npos);
    } else {
      EXPECT_EQ(c.stop, ControlStop::none) << controller.stop_message();
      EXPECT_NEAR(c.estimate[0], 0.04, 1e-4);
    }
  }
  // And the other way round: encoders beyond the limit, the estimate inside it.
  ASSERT_TRUE(arm.inverse(Eigen::Vector2d(0.06, 0.0), q));
  Controller controller(o);
  ShiftedSource source(Eigen::Vector2d(-0.02, 0.0), true);
  controller.set_position_source(&source);
  Command c;
  controller.step(at_joints(o, 0.0, q), c);
  EXPECT_EQ(c.stop, ControlStop::none) << controller.stop_message();
}

TEST(PositionReference, TheStartPositionIsJudgedOnTheEstimate) {
  ControllerOptions o = paper_options(0.05);
  o.run.start_tolerance = 0.005;
  const PanTiltArm arm(o.pan_tilt);
  Eigen::Vector2d q;
  ASSERT_TRUE(arm.inverse(Eigen::Vector2d(0.05, 0.0), q));  // the encoders at start_y
  for (bool use : {true, false}) {
    Controller controller(o);
    ShiftedSource source(Eigen::Vector2d(0.01, 0.0), use);  // the estimate 10 mm off
    controller.set_position_source(&source);
    Command c;
    controller.step(at_joints(o, 0.0, q), c);
    EXPECT_EQ(c.stop, use ? ControlStop::start_position : ControlStop::none) << controller.stop_message();
  }
}

TEST(PositionReference, TheOnlineEstimatorsFirstEstimateDecidesTheStart) {
  // A pan gap of [0, 60] mrad: before any PSD sample the estimator puts the gap at its centre,
  // 30 mrad, so its tool centre is ~10 mm (link 0.35 m) below the encoders' in y. Encoders at
  // start_y: the start check passes on the encoders and fails on the estimate, and the other
  // way round with start_y at the estimate.
  const double gap_centre = 0.03;
  for (bool at_estimate : {false, true}) {
    for (PositionReference reference : {PositionReference::encoder, PositionReference::estimate}) {
      const PanTiltArm arm(paper_options(0.0).pan_tilt);
      Eigen::Vector2d q;
      ASSERT_TRUE(arm.inverse(Eigen::Vector2d(0.05, 0.0), q));
      const double estimate_y = arm.forward(q - Eigen::Vector2d(gap_centre, 0.0))[0];
      ControllerOptions o = paper_options(at_estimate ? estimate_y : 0.05);
      o.run.start_tolerance = 0.003;
      OnlineEstimatorOptions e = online_estimator_options(o);
      e.deadband_plus = {{2.0 * gap_centre, 0.0}};
      e.deadband_minus = {{0.0, 0.0}};
      Controller controller(o);
      controller.use_estimator(CubicMap(), e, reference);
      Command c;
      controller.step(at_joints(o, 0.0, q), c);
      ASSERT_TRUE(c.has_online_estimate);
      EXPECT_NEAR(c.online.tool_centre[0], estimate_y, 2e-4);
      const bool judged_on_estimate = reference == PositionReference::estimate;
      const bool passes = judged_on_estimate == at_estimate;
      EXPECT_EQ(c.stop, passes ? ControlStop::none : ControlStop::start_position)
          << "start at the " << (at_estimate ? "estimate" : "encoders") << ", reference "
          << (judged_on_estimate ? "estimate" : "encoder") << ": " << controller.stop_message();
    }
  }
}
