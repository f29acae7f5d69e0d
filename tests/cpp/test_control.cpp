#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <new>
#include <random>
#include <string>

#include <Eigen/LU>

#include "psdtrace/control.hpp"
#include "psdtrace/error.hpp"
#include "psdtrace/sim/plant.hpp"

#include "allocation_counter.hpp"  // the binary's counting operator new (test_allocation_counter.cpp)

using namespace psdtrace;

namespace {

ControllerOptions paper_options(double start_y = 0.1) {
  PlantOptions plant = PlantOptions::preset("paper");
  FollowerOptions follower;
  return nominal_controller_options(plant, follower, start_y, 120.0);
}

Measurement at_counts(double time, std::int64_t x, std::int64_t pan, std::int64_t tilt) {
  Measurement m;
  m.time = time;
  m.joint_count = 3;
  m.encoder_counts = {x, pan, tilt};
  return m;
}

}  // namespace

TEST(Control, TheTickAllocatesNothingOverTenThousandTicks) {
  // A real closed loop (full PSD: raw electrode frames through the chain every tick); only the
  // controller's tick is counted, the plant and the record are not.
  const PlantOptions plant_options = PlantOptions::preset("paper");
  const Contour contour = Contour::sinusoid();
  Plant plant(plant_options, contour);
  const Eigen::Vector2d start(0.1, 0.05);
  plant.reset_at(start);
  Controller controller(paper_options(start[0]));
  PlantFrame frame;
  PlantTruth truth;
  Command command;
  Eigen::Vector3d rates = Eigen::Vector3d::Zero();
  long ticks_with_psd = 0;
  long long allocations = 0;
  for (int k = 0; k < 10000; ++k) {
    plant.step(rates, frame, truth);
    Measurement m = at_counts(frame.time, frame.encoder_counts[0], frame.encoder_counts[1], frame.encoder_counts[2]);
    m.force_counts = frame.force_counts;
    m.psd_raw = frame.psd_raw.data();
    m.psd_frames = frame.psd_raw.size() / 4;
    const long long before = psdtrace_test_allocations.load();
    controller.step(m, command);
    allocations += psdtrace_test_allocations.load() - before;
    ticks_with_psd += command.psd_samples > 0 ? 1 : 0;
    rates = Eigen::Vector3d(command.joint_rates[0], command.joint_rates[1], command.joint_rates[2]);
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_GT(ticks_with_psd, 5000);  // the chain really ran
  EXPECT_FALSE(controller.safety_stop()) << controller.stop_message();
  EXPECT_EQ(controller.psd_overflows(), 0);
  // The counter does count: the record sink beside the tick allocates, and is seen.
  ControllerRecord record;
  const long long before = psdtrace_test_allocations.load();
  Measurement m = at_counts(1.0, 0, 0, 0);
  record.append(m, command, controller.tick_psd());
  EXPECT_GT(psdtrace_test_allocations.load() - before, 0);
}

TEST(Control, TheTickWithTheOnlineEstimatorAllocatesNothingAndRecordsTheEstimate) {
  // The online estimator (issue 14) behind the PositionSource hook: every tick runs it on the
  // encoders and the tick's PSD samples; still no allocation, and the record sink gets its group.
  const PlantOptions plant_options = PlantOptions::preset("paper");
  const Contour contour = Contour::sinusoid();
  Plant plant(plant_options, contour);
  const Eigen::Vector2d start(0.1, 0.05);
  plant.reset_at(start);
  const ControllerOptions options = paper_options(start[0]);
  Controller controller(options);
  const OnlineEstimatorOptions estimator_options = online_estimator_options(options);
  EXPECT_GT(estimator_options.encoder_quantum[0], 0.0);
  EXPECT_GT(estimator_options.encoder_quantum[1], 0.0);
  controller.use_estimator(CubicMap(), estimator_options, PositionReference::encoder);
  ASSERT_NE(controller.estimator(), nullptr);
  EXPECT_EQ(controller.position_reference(), PositionReference::encoder);
  PlantFrame frame;
  PlantTruth truth;
  Command command;
  ControllerRecord record;
  Eigen::Vector3d rates = Eigen::Vector3d::Zero();
  long long allocations = 0;
  const int ticks = 2000;
  for (int k = 0; k < ticks; ++k) {
    plant.step(rates, frame, truth);
    Measurement m = at_counts(frame.time, frame.encoder_counts[0], frame.encoder_counts[1], frame.encoder_counts[2]);
    m.force_counts = frame.force_counts;
    m.psd_raw = frame.psd_raw.data();
    m.psd_frames = frame.psd_raw.size() / 4;
    const long long before = psdtrace_test_allocations.load();
    controller.step(m, command);
    allocations += psdtrace_test_allocations.load() - before;
    record.append(m, command, controller.tick_psd());
    ASSERT_TRUE(command.has_online_estimate);
    rates = Eigen::Vector3d(command.joint_rates[0], command.joint_rates[1], command.joint_rates[2]);
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_FALSE(controller.safety_stop()) << controller.stop_message();
  EXPECT_EQ(record.estimate_status.size(), static_cast<std::size_t>(ticks));
  EXPECT_EQ(record.estimate_tool_centre.size(), static_cast<std::size_t>(2 * ticks));
  EXPECT_EQ(record.estimate_covariance.size(), static_cast<std::size_t>(4 * ticks));
  EXPECT_TRUE(controller.estimate().tool_centre.allFinite());
  // After the first tick it is too late.
  EXPECT_THROW(controller.use_estimator(CubicMap(), estimator_options, PositionReference::estimate), InvalidArgument);
}

TEST(Control, EncoderCountsBecomeJointPositionsWithSignZeroAndSide) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    ControllerOptions o = paper_options();
    o.limits.y_min = -10, o.limits.y_max = 10, o.limits.z_min = -10, o.limits.z_max = 10;
    o.run.start_tolerance = std::numeric_limits<double>::infinity();
    std::array<std::int64_t, 3> counts{};
    for (std::size_t k = 0; k < 3; ++k) {
      JointOptions& j = o.joints[k];
      j.gear_ratio = 1.0 + 100.0 * std::abs(uniform(rng));
      j.encoder_counts_per_revolution = 1 + static_cast<int>(5000 * std::abs(uniform(rng)));
      j.encoder_side = uniform(rng) > 0 ? EncoderSide::motor : EncoderSide::joint;
      j.sign = uniform(rng) > 0 ? 1 : -1;
      j.zero_offset = 0.1 * uniform(rng);
      j.min = -100, j.max = 100;
      counts[k] = static_cast<std::int64_t>(1e5 * uniform(rng));
    }
    Controller controller(o);
    Command c;
    controller.step(at_counts(0.0, counts[0], counts[1], counts[2]), c);
    for (std::size_t k = 0; k < 3; ++k) {
      const JointOptions& j = o.joints[k];
      const double per_count = j.travel_per_revolution /
                               (j.encoder_counts_per_revolution * (j.encoder_side == EncoderSide::motor ? j.gear_ratio : 1.0));
      EXPECT_NEAR(c.joint_positions[k], j.zero_offset + j.sign * per_count * counts[k], 1e-12 * (1 + std::abs(c.joint_positions[k])));
    }
    const PanTiltArm arm(o.pan_tilt);
    const Eigen::Vector2d tip = arm.forward(Eigen::Vector2d(c.joint_positions[1], c.joint_positions[2]));
    EXPECT_EQ(c.encoder_tool_centre, tip);
    EXPECT_EQ(c.estimate, tip);  // no position source: the encoder estimate
  }
}

TEST(Control, ForceCountsThroughTheMatrixOffsetAndAxes) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  for (int trial = 0; trial < 100; ++trial) {
    for (ForceAxes axes : {ForceAxes::robot, ForceAxes::tool}) {
      ControllerOptions o = paper_options();
      o.run.start_tolerance = std::numeric_limits<double>::infinity();
      o.limits.force_limit = 1e9;
      o.force_sensor.axes = axes;
      o.force_sensor.counts_to_newton = {{0.01 * (1 + 0.1 * uniform(rng)), 0.002 * uniform(rng),
                                          0.002 * uniform(rng), -0.01 * (1 + 0.1 * uniform(rng))}};
      o.force_sensor.offset_counts = {{30 * uniform(rng), 30 * uniform(rng)}};
      Controller controller(o);
      Measurement m = at_counts(0.0, 0, static_cast<std::int64_t>(2000 * uniform(rng)),
                                static_cast<std::int64_t>(2000 * uniform(rng)));
      m.force_counts = {static_cast<std::int32_t>(1000 * uniform(rng)), static_cast<std::int32_t>(1000 * uniform(rng))};
      Command c;
      controller.step(m, c);
      Eigen::Matrix2d matrix;
      matrix << o.force_sensor.counts_to_newton[0], o.force_sensor.counts_to_newton[1],
          o.force_sensor.counts_to_newton[2], o.force_sensor.counts_to_newton[3];
      const Eigen::Vector2d sensed =
          matrix * Eigen::Vector2d(m.force_counts[0] - o.force_sensor.offset_counts[0],
                                   m.force_counts[1] - o.force_sensor.offset_counts[1]);
      if (axes == ForceAxes::robot) {
        EXPECT_LT((c.force - sensed).norm(), 1e-12);
      } else {  // the sensor reads the robot-axes force through its axes: A^T F = F_s
        const Eigen::Matrix2d a = PanTiltArm(o.pan_tilt).sensor_axes(c.arm_joints);
        EXPECT_LT((a.transpose() * c.force - sensed).norm(), 1e-12);
      }
    }
  }
}

TEST(Control, TheLinearAxisKeepsTheToolInThePlane) {
  ControllerOptions o = paper_options();
  o.run.start_tolerance = std::numeric_limits<double>::infinity();
  o.follower.zeroing_duration = 0.0;  // approach at once: a downward command
  o.follower.approach_speed = 0.01;
  const PanTiltArm arm(o.pan_tilt);
  const JointOptions& lx = o.joints[0];
  const double per_count = lx.travel_per_revolution / (lx.encoder_counts_per_revolution * lx.gear_ratio);
  for (double pan : {-0.25, 0.0, 0.3}) {
    for (double tilt : {-0.1, 0.12}) {
      const Eigen::Vector2d q(pan, tilt);
      const double counts_per_rad = o.joints[1].encoder_counts_per_revolution * o.joints[1].gear_ratio / (2 * M_PI);
      const auto pan_counts = static_cast<std::int64_t>(std::llround(pan * counts_per_rad));
      const auto tilt_counts = static_cast<std::int64_t>(std::llround(tilt * counts_per_rad));
      Controller probe(o);
      Command c;
      probe.step(at_counts(0.0, 0, pan_counts, tilt_counts), c);
      const double wanted = arm.linear_axis(c.arm_joints);
      const auto x_counts = static_cast<std::int64_t>(std::llround(wanted / per_count));
      Controller controller(o);
      controller.step(at_counts(0.0, x_counts, pan_counts, tilt_counts), c);
      ASSERT_EQ(c.stop, ControlStop::none) << controller.stop_message();
      ASSERT_GT(c.velocity.norm(), 0.0);
      // The arm's rates realise the velocity; the linear rate follows the plane.
      const double dt = 1e-6;
      const Eigen::Vector2d next = c.arm_joints + dt * Eigen::Vector2d(c.joint_rates[1], c.joint_rates[2]);
      EXPECT_LT(((arm.forward(next) - arm.forward(c.arm_joints)) / dt - c.velocity).norm(), 1e-6);
      const double plane_rate = (arm.linear_axis(next) - arm.linear_axis(c.arm_joints)) / dt;
      const double correction = o.linear_axis_gain * (wanted - c.joint_positions[0]);
      EXPECT_NEAR(c.joint_rates[0], plane_rate + correction, 1e-7);
    }
  }
  // Away from the plane, the correction pulls it back.
  Controller controller(o);
  Command c;
  controller.step(at_counts(0.0, -100, 0, 0), c);  // x < plane_x - l = 0 at the centre
  EXPECT_NEAR(c.joint_rates[0], o.linear_axis_gain * 100 * per_count, 1e-12);
}

TEST(Control, ReachingASoftLimitIsASafetyStopNamingIt) {
  struct Case {
    const char* limit;
    double y, z;
  };
  for (const Case& k : {Case{"y_max", 0.31, 0.0}, Case{"y_min", -0.31, 0.0}, Case{"z_max", 0.0, 0.31},
                        Case{"z_min", 0.0, -0.31}}) {
    ControllerOptions o = paper_options();
    o.run.start_tolerance = std::numeric_limits<double>::infinity();
    const PanTiltArm arm(o.pan_tilt);
    Eigen::Vector2d q;
    ASSERT_TRUE(arm.inverse(Eigen::Vector2d(k.y, k.z), q));
    const double counts_per_rad = o.joints[1].encoder_counts_per_revolution * o.joints[1].gear_ratio / (2 * M_PI);
    Controller controller(o);
    Command c;
    controller.step(at_counts(0.0, 0, std::llround(q[0] * counts_per_rad), std::llround(q[1] * counts_per_rad)), c);
    EXPECT_EQ(c.stop, ControlStop::position_limit) << k.limit;
    EXPECT_TRUE(controller.safety_stop());
    const std::string message = controller.stop_message();
    EXPECT_NE(message.find(std::string("limits.") + k.limit), std::string::npos) << message;
    for (double rate : c.joint_rates) EXPECT_EQ(rate, 0.0);
    // Latched: back inside, still stopped.
    controller.step(at_counts(0.001, 0, 0, 0), c);
    EXPECT_EQ(c.stop, ControlStop::position_limit);
  }
  // A joint limit.
  ControllerOptions o = paper_options();
  o.run.start_tolerance = std::numeric_limits<double>::infinity();
  o.joints[1].max = 0.05;
  Controller joint_limited(o);
  Command c;
  const double counts_per_rad = o.joints[1].encoder_counts_per_revolution * o.joints[1].gear_ratio / (2 * M_PI);
  joint_limited.step(at_counts(0.0, 0, std::llround(0.06 * counts_per_rad), 0), c);
  EXPECT_EQ(c.stop, ControlStop::joint_limit);
  EXPECT_NE(std::string(joint_limited.stop_message()).find("joints.pan.max"), std::string::npos);
  // The force limit.
  o = paper_options();
  o.run.start_tolerance = std::numeric_limits<double>::infinity();
  o.limits.force_limit = 3.0;
  Controller force_limited(o);
  Measurement m = at_counts(0.0, 0, 0, 0);
  m.force_counts = {0, 400};  // 400 LSB of 9.8 mN: 3.9 N
  force_limited.step(m, c);
  EXPECT_EQ(c.stop, ControlStop::force_limit);
  EXPECT_NE(std::string(force_limited.stop_message()).find("limits.force_limit = 3"), std::string::npos);
  // The start position.
  o = paper_options(0.2);
  Controller wrong_start(o);
  wrong_start.step(at_counts(0.0, 0, 0, 0), c);
  EXPECT_EQ(c.stop, ControlStop::start_position);
  EXPECT_NE(std::string(wrong_start.stop_message()).find("run.start_y"), std::string::npos);
  // A wrong joint count.
  Controller miscounted(paper_options());
  Measurement two = at_counts(0.0, 0, 0, 0);
  two.joint_count = 2;
  miscounted.step(two, c);
  EXPECT_EQ(c.stop, ControlStop::bad_measurement);
}

TEST(Control, TheSpeedAndJointRatesAreBounded) {
  ControllerOptions o = paper_options();
  o.run.start_tolerance = std::numeric_limits<double>::infinity();
  o.follower.zeroing_duration = 0.0;
  o.follower.approach_speed = 0.02;
  o.follower.max_velocity_z = 0.02;
  o.limits.max_speed = 0.005;
  Controller controller(o);
  Command c;
  controller.step(at_counts(0.0, 0, 0, 0), c);
  EXPECT_NEAR(c.velocity.norm(), 0.005, 1e-12);
  o.limits.max_speed = 0.05;
  o.joints[2].max_rate = 0.01;  // tilt
  Controller slow(o);
  slow.step(at_counts(0.0, 0, 0, 0), c);
  EXPECT_LE(std::abs(c.joint_rates[2]), 0.01 + 1e-15);
  EXPECT_NEAR(std::abs(c.joint_rates[2]), 0.01, 1e-12);
}

TEST(Control, APlanar2RArmDrivesTwoJoints) {
  ControllerOptions o;
  o.arm = ArmType::planar_2r;
  o.follower.zeroing_duration = 0.0;
  o.run.start_tolerance = std::numeric_limits<double>::infinity();
  o.limits.z_min = -1, o.limits.z_max = 1, o.limits.y_min = -1, o.limits.y_max = 1;
  for (std::size_t k = 0; k < 2; ++k) o.joints[k].min = -3, o.joints[k].max = 3;
  Controller controller(o);
  EXPECT_EQ(controller.joint_count(), 2u);
  const double counts_per_rad = o.joints[0].encoder_counts_per_revolution * o.joints[0].gear_ratio / (2 * M_PI);
  Measurement m;
  m.joint_count = 2;
  m.encoder_counts = {std::llround(0.3 * counts_per_rad), std::llround(0.8 * counts_per_rad), 0};
  Command c;
  controller.step(m, c);
  ASSERT_EQ(c.stop, ControlStop::none) << controller.stop_message();
  const Planar2RArm arm(o.planar_2r);
  EXPECT_LT((arm.jacobian(c.arm_joints) * Eigen::Vector2d(c.joint_rates[0], c.joint_rates[1]) - c.velocity).norm(), 1e-12);
  EXPECT_EQ(c.joint_rates[2], 0.0);
  EXPECT_STREQ(joint_name(ArmType::planar_2r, 1), "elbow");
  EXPECT_STREQ(joint_name(ArmType::pan_tilt, 0), "linear_x");
}

TEST(Control, BadOptionsNameTheirKey) {
  struct Case {
    std::function<void(ControllerOptions&)> change;
    const char* key;
  };
  const Case cases[] = {
      {[](ControllerOptions& o) { o.joints[1].gear_ratio = 0; }, "joints.pan.gear_ratio"},
      {[](ControllerOptions& o) { o.joints[2].sign = 2; }, "joints.tilt.sign"},
      {[](ControllerOptions& o) { o.joints[0].max = o.joints[0].min; }, "joints.linear_x.max"},
      {[](ControllerOptions& o) { o.joints[1].deadband_minus = 0.1, o.joints[1].deadband_plus = 0.0; },
       "joints.pan.deadband_minus"},
      {[](ControllerOptions& o) { o.force_sensor.counts_to_newton = {{1, 2, 2, 4}}; }, "force_sensor.counts_to_newton"},
      {[](ControllerOptions& o) { o.limits.y_max = -1; }, "limits.y_max"},
      {[](ControllerOptions& o) { o.limits.max_speed = NAN; }, "limits.max_speed"},
      {[](ControllerOptions& o) { o.run.control_rate = 500; }, "follower.control_period"},
      {[](ControllerOptions& o) { o.tool_radius = -1; }, "robot.tool_radius"},
  };
  for (const Case& k : cases) {
    ControllerOptions o = paper_options();
    k.change(o);
    try {
      Controller controller(o);
      ADD_FAILURE() << k.key;
    } catch (const InvalidArgument& error) {
      EXPECT_NE(std::string(error.what()).find(k.key), std::string::npos) << error.what();
    }
  }
  // Unknown deadbands are allowed (fusion identifies them).
  ControllerOptions o = paper_options();
  o.joints[1].deadband_plus = o.joints[1].deadband_minus = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NO_THROW(Controller{o});
}

// The host's unit helpers against their definitions, on seeded random joints and sensors; the
// simulated sensor's LSB and the chain's slot LEDs agree with them.
TEST(ControlUnits, EncoderQuantumForceLsbAndSlotLedFollowTheirDefinitions) {
  std::mt19937 rng(15);
  std::uniform_int_distribution<int> counts(64, 20000), bits(2, 24), leds(1, 8);
  std::uniform_real_distribution<double> gear(1.0, 120.0), travel(0.001, 7.0), scale(0.5, 500.0);
  for (int trial = 0; trial < 200; ++trial) {
    JointOptions joint;
    joint.encoder_counts_per_revolution = counts(rng);
    joint.gear_ratio = gear(rng);
    joint.travel_per_revolution = travel(rng);
    joint.encoder_side = trial % 2 ? EncoderSide::motor : EncoderSide::joint;
    const double per_joint_turn = joint.encoder_counts_per_revolution * (trial % 2 ? joint.gear_ratio : 1.0);
    EXPECT_DOUBLE_EQ(encoder_quantum(joint), joint.travel_per_revolution / per_joint_turn);
    // one count more moves the joint by one quantum (sign +1, zero offset 0)
    EXPECT_NEAR(joint_position(joint, 1001) - joint_position(joint, 1000), encoder_quantum(joint),
                1e-9 * encoder_quantum(joint) + 1e-15);

    ForceCalibration host;
    host.adc_bits = bits(rng);
    host.full_scale = scale(rng);
    EXPECT_DOUBLE_EQ(force_lsb(host), host.full_scale / std::pow(2.0, host.adc_bits - 1));
    ForceSensorOptions simulated;
    simulated.adc_bits = host.adc_bits;
    simulated.full_scale = host.full_scale;
    EXPECT_DOUBLE_EQ(ForceSensor(simulated).lsb(), force_lsb(host));

    PsdChainOptions chain;
    chain.led_count = leds(rng);
    for (std::int64_t slot : {std::int64_t{0}, std::int64_t{trial}, std::int64_t{1} << 40}) {
      EXPECT_EQ(slot_led(chain, slot), static_cast<std::int32_t>(slot % chain.led_count));
    }
  }
}
