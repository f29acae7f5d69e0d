#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

#include "psdtrace/error.hpp"
#include "psdtrace/sim/closed_loop.hpp"

using namespace psdtrace;

namespace {

struct RunSummary {
  std::string end_reason;
  double contact_fraction = 0.0;   // of the following ticks, truth in contact
  double force_rms_error = 0.0;    // |F| - setpoint over the following ticks [N]
  double mean_shift_y = 0.0;       // mean (encoder tip - true tip) in y over following [m]
  double mean_shift_z = 0.0;
  int wall_entries = 0, edge_entries = 0;
  double duration = 0.0;
};

RunSummary run(const std::string& preset, const Contour& contour, bool fast) {
  PlantOptions plant = PlantOptions::preset(preset);
  plant.fast_psd = fast;
  FollowerOptions follower;
  ClosedLoop loop(plant, contour, follower, ClosedLoopOptions());
  while (!loop.finished()) loop.advance(1000);
  const ControllerRecord& r = loop.record();
  const ClosedLoopTruth& t = loop.truth();
  RunSummary s;
  s.end_reason = loop.end_reason();
  s.duration = loop.time();
  std::size_t following = 0, touching = 0;
  double force_error2 = 0.0;
  FollowerState previous = FollowerState::zeroing;
  for (std::size_t k = 0; k < r.size(); ++k) {
    const auto state = static_cast<FollowerState>(r.state[k]);
    if (state == FollowerState::wall_rising && previous != state) ++s.wall_entries;
    if (state == FollowerState::edge_falling && previous != state) ++s.edge_entries;
    previous = state;
    if (!is_following(state)) continue;
    ++following;
    touching += t.in_contact[k];
    const double force = std::hypot(t.force[2 * k], t.force[2 * k + 1]);
    force_error2 += (force - follower.force_setpoint) * (force - follower.force_setpoint);
    s.mean_shift_y += r.encoder_tool_centre[2 * k] - t.tool_centre[2 * k];
    s.mean_shift_z += r.encoder_tool_centre[2 * k + 1] - t.tool_centre[2 * k + 1];
  }
  if (following > 0) {
    s.contact_fraction = static_cast<double>(touching) / following;
    s.force_rms_error = std::sqrt(force_error2 / following);
    s.mean_shift_y /= following;
    s.mean_shift_z /= following;
  }
  return s;
}

}  // namespace

TEST(ClosedLoop, PaperSinusoidRunsToTheEndWithContactKeptAndTheEncoderPathShifted) {
  const RunSummary s = run("paper", Contour::sinusoid(), false);
  EXPECT_EQ(s.end_reason, "end of travel");
  EXPECT_GT(s.contact_fraction, 0.97);
  EXPECT_LT(s.force_rms_error, 0.6);
  // Moving in -y the motors lead the joints by the pan deadband: the encoder path is ahead.
  EXPECT_LT(s.mean_shift_y, -0.015);
  EXPECT_GT(s.mean_shift_y, -0.035);
  std::printf("sinusoid: %.1f s, contact %.3f, force rms %.3f N, shift y %.2f mm z %.2f mm\n", s.duration,
              s.contact_fraction, s.force_rms_error, 1e3 * s.mean_shift_y, 1e3 * s.mean_shift_z);
}

TEST(ClosedLoop, PaperStepEntersAndLeavesTheWallStatesAtEachWall) {
  const RunSummary s = run("paper", Contour::step90(), false);
  EXPECT_EQ(s.end_reason, "end of travel");
  EXPECT_GT(s.contact_fraction, 0.95);
  EXPECT_GE(s.wall_entries, 1);
  EXPECT_GE(s.edge_entries, 1);
  std::printf("step90: %.1f s, contact %.3f, force rms %.3f N, shift y %.2f mm, walls %d, edges %d\n", s.duration,
              s.contact_fraction, s.force_rms_error, 1e3 * s.mean_shift_y, s.wall_entries, s.edge_entries);
}

TEST(ClosedLoop, TypicalPresetFollowsBothContoursInFastPsdMode) {
  for (const Contour& contour : {Contour::sinusoid(), Contour::step90()}) {
    const RunSummary s = run("typical", contour, true);
    EXPECT_EQ(s.end_reason, "end of travel");
    EXPECT_GT(s.contact_fraction, 0.95);
    EXPECT_LT(std::abs(s.mean_shift_y), 0.003);
  }
}

TEST(ClosedLoop, BadOptionsNameTheField) {
  ClosedLoopOptions options;
  options.start_clearance = 0.0;
  EXPECT_THROW(ClosedLoop(PlantOptions::preset("paper"), Contour::sinusoid(), FollowerOptions(), options),
               InvalidArgument);
  FollowerOptions follower;
  follower.control_period = 0.002;
  try {
    ClosedLoop(PlantOptions::preset("paper"), Contour::sinusoid(), follower, ClosedLoopOptions());
    FAIL();
  } catch (const InvalidArgument& error) {
    EXPECT_NE(std::string(error.what()).find("follower.control_period"), std::string::npos);
  }
  PlantOptions plant = PlantOptions::preset("paper");
  plant.physics_rate = 1500.0;
  EXPECT_THROW(Plant(plant, Contour::sinusoid()), InvalidArgument);
  EXPECT_THROW(PlantOptions::preset("cheap"), InvalidArgument);
}

TEST(ClosedLoop, AControllerFedPlantFramesReproducesTheClosedLoop) {
  // What `psdtrace run` does over a link: plant frames in, joint rates out, one tick at a time.
  PlantOptions plant_options = PlantOptions::preset("paper");
  const Contour contour = Contour::step90();
  ClosedLoopOptions options;
  options.max_duration = 3.0;
  ClosedLoop loop(plant_options, contour, FollowerOptions(), options);
  while (!loop.finished()) loop.advance(500);

  Plant plant(plant_options, contour);
  plant.reset_at(loop.start_position());
  Controller controller(nominal_controller_options(plant_options, FollowerOptions(), options.start_y, 3.0));
  ControllerRecord record;
  PlantFrame frame;
  PlantTruth truth;
  Command command;
  Eigen::Vector3d rates = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < loop.record().size(); ++k) {
    plant.step(rates, frame, truth);
    Measurement m;
    m.time = frame.time;
    m.joint_count = 3;
    m.encoder_counts = frame.encoder_counts;
    m.force_counts = frame.force_counts;
    m.psd_raw = frame.psd_raw.data();
    m.psd_frames = frame.psd_raw.size() / 4;
    controller.step(m, command);
    record.append(m, command, controller.tick_psd());
    rates = Eigen::Vector3d(command.joint_rates[0], command.joint_rates[1], command.joint_rates[2]);
  }
  EXPECT_EQ(record.joint_count, 3u);
  EXPECT_EQ(record.encoder_counts, loop.record().encoder_counts);
  EXPECT_EQ(record.joint_rate_command, loop.record().joint_rate_command);
  EXPECT_EQ(record.psd.u, loop.record().psd.u);
  EXPECT_GT(loop.record().psd.size(), 2000u);
}

TEST(ClosedLoop, StartsJustAboveTheContourUnderTheTool) {
  // The step's floor under y = 0.1 m, not its block top: a few segments and no vertex there.
  const ClosedLoopOptions options;
  ClosedLoop loop(PlantOptions::preset("paper"), Contour::step90(), FollowerOptions(), options);
  const double floor = -0.03 * 0.08 / 0.22;
  EXPECT_NEAR(loop.start_position()[1], floor + 0.005 + options.start_clearance, 1e-12);
}
